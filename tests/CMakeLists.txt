include(GoogleTest)

# geoposed_test(NAME SOURCES... LIBS ...): one GoogleTest executable registered with CTest.
function(geoposed_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} geoposed_test_support GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

add_library(geoposed_test_support STATIC support/temp_dir.cpp support/run.cpp support/euroc_fixture.cpp)
target_include_directories(geoposed_test_support PUBLIC support)
target_link_libraries(geoposed_test_support PUBLIC geoposed::options GTest::gtest)
target_compile_definitions(geoposed_test_support PUBLIC
  GEOPOSED_BINARY="$<TARGET_FILE:geoposed>"
  GEOPOSECTL_BINARY="$<TARGET_FILE:geoposectl>")
add_dependencies(geoposed_test_support geoposed geoposectl)

# One folder per module, mirroring the source tree.
foreach(module core drivers fusion slam proto tools daemon fuzz package)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
