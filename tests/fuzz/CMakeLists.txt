# Fuzz targets for every parser of outside input (docs/testing.md, "Fuzzing"): a request body,
# a fleet file, a map in our text format, a ROS map (YAML, PGM, named points), a scenario file,
# the fleet's messages. Each source is built two ways:
#  - always, with replay_main.cpp, as fuzz_<name>_replay: the ctest fuzz.<name>.corpus (unit
#    tier) replays corpus/<name>/, the seeds and every input that once crashed it;
#  - with -DHMR_FUZZ=ON and clang, as the libFuzzer target fuzz_<name>, which short_runs.sh
#    builds and runs for a bounded, seeded while (the ctest fuzz.short_runs).
set(HMR_FUZZ_TARGETS request_json fleet_json map_text ros_map scenario_json messages)
set(HMR_FUZZ_LINK_request_json hmr::core)
set(HMR_FUZZ_LINK_fleet_json hmr::core)
set(HMR_FUZZ_LINK_map_text hmr::core)
set(HMR_FUZZ_LINK_ros_map hmr::core)
set(HMR_FUZZ_LINK_scenario_json hmr::eval)
set(HMR_FUZZ_LINK_messages hmr::messages)

foreach(name ${HMR_FUZZ_TARGETS})
  if(HMR_FUZZ)
    add_executable(fuzz_${name} ${name}.cpp)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(fuzz_${name}_replay ${name}.cpp replay_main.cpp)
  endif()
endforeach()
foreach(name ${HMR_FUZZ_TARGETS})
  foreach(target fuzz_${name} fuzz_${name}_replay)
    if(TARGET ${target})
      target_link_libraries(${target} PRIVATE ${HMR_FUZZ_LINK_${name}})
      target_compile_definitions(${target} PRIVATE HMR_DATA_DIR="${HMR_DATA_DIR}")  # the shipped fleet and map
      hmr_warnings(${target})
    endif()
  endforeach()
  if(TARGET fuzz_${name}_replay AND BUILD_TESTING)
    add_test(NAME fuzz.${name}.corpus COMMAND fuzz_${name}_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    set_tests_properties(fuzz.${name}.corpus PROPERTIES LABELS unit TIMEOUT 120)
  endif()
endforeach()

if(BUILD_TESTING AND NOT HMR_FUZZ)
  # A bounded, seeded libFuzzer run of every target, in a clang build of its own.
  add_test(NAME fuzz.short_runs
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/short_runs.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/fuzz-build)
  set_tests_properties(fuzz.short_runs PROPERTIES LABELS integration TIMEOUT 1200 RESOURCE_LOCK cores)
endif()
