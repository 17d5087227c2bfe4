# Compiler warnings and sanitizers, applied through the interface target
# geoposed::options that every geoposed target links.
add_library(geoposed_options INTERFACE)
add_library(geoposed::options ALIAS geoposed_options)

target_compile_options(geoposed_options INTERFACE -Wall -Wextra -Wpedantic)

if(GEOPOSED_SANITIZE)
  target_compile_options(geoposed_options INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(geoposed_options INTERFACE -fsanitize=address,undefined)
endif()

# GEOPOSED_FUZZ (clang only; scripts/fuzz): every library is built with libFuzzer's
# coverage instrumentation, and the harnesses in tests/fuzz/ link libFuzzer's main.
if(GEOPOSED_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "GEOPOSED_FUZZ needs clang (CXX=clang++), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  target_compile_options(geoposed_options INTERFACE -fsanitize=fuzzer-no-link)
endif()
