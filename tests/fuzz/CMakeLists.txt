# Fuzz harnesses (tests/fuzz/fuzz_target.hpp): one per parser of outside input.
#
# geoposed_fuzz(NAME SOURCE LIBS...) builds fuzz_NAME:
#  * GEOPOSED_FUZZ=ON (clang): a libFuzzer binary, run by scripts/fuzz;
#  * otherwise: linked to replay_main.cpp and registered with CTest as fuzz.NAME, which
#    runs the seed corpus corpus/NAME/ and GEOPOSED_FUZZ_MUTATIONS seeded mutations of it
#    (the suite's short, reproducible run; not coverage-guided).
set(GEOPOSED_FUZZ_MUTATIONS 20000 CACHE STRING "Mutations per harness in the test suite's short fuzz run")

function(geoposed_fuzz name source)
  set(target fuzz_${name})
  if(GEOPOSED_FUZZ)
    add_executable(${target} ${source})
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${target} ${source} replay_main.cpp)
    add_test(NAME fuzz.${name}
             COMMAND ${target} --mutations ${GEOPOSED_FUZZ_MUTATIONS} --seed 1
                     ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(fuzz.${name} PROPERTIES TIMEOUT 300 LABELS fuzz)
  endif()
  target_link_libraries(${target} PRIVATE ${ARGN} geoposed::options)
endfunction()

geoposed_fuzz(nmea nmea_fuzz.cpp geoposed::nmea nlohmann_json::nlohmann_json)
geoposed_fuzz(frame frame_fuzz.cpp geoposed::proto)
geoposed_fuzz(session session_fuzz.cpp geoposed::core)
geoposed_fuzz(session_yaml session_yaml_fuzz.cpp geoposed::core)
geoposed_fuzz(config config_fuzz.cpp geoposed::app)
geoposed_fuzz(publisher publisher_fuzz.cpp geoposed::service geoposed::proto)
geoposed_fuzz(gpsd gpsd_fuzz.cpp geoposed::service nlohmann_json::nlohmann_json)
geoposed_fuzz(reference reference_fuzz.cpp geoposed::bench)
