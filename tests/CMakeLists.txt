include(GoogleTest)

# Test tiers (docs/testing.md): every test carries exactly one as its ctest label, and a TIMEOUT
# (its tier's default, or a longer one where it measures longer).
#   unit         in-process, seconds, starts no executable     ctest -L unit -j2
#   integration  starts executables or scripts                 ctest -L integration
#   fleet        starts dozens of processes, so takes the      ctest -L fleet -j1
#                whole machine: RUN_SERIAL
# The integration tests that keep both cores busy or are timed against the clock also hold the
# resource lock `cores`, so ctest runs one of them at a time.
set(HMR_TEST_TIERS unit integration fleet)
string(REPLACE ";" ", " HMR_TEST_TIER_NAMES "${HMR_TEST_TIERS}")  # for messages
set(HMR_TEST_TIMEOUT_unit 60)
set(HMR_TEST_TIMEOUT_integration 120)
set(HMR_TEST_TIMEOUT_fleet 600)

# The ctest properties that a test of `tier` gets: its label, a TIMEOUT (`timeout` seconds, or
# the tier's default if empty), RUN_SERIAL for the fleet tier.
function(hmr_tier_properties out test tier timeout)
  if(NOT tier IN_LIST HMR_TEST_TIERS)
    message(FATAL_ERROR "test ${test}: tier '${tier}' is not one of ${HMR_TEST_TIER_NAMES}")
  endif()
  if(NOT timeout)
    set(timeout ${HMR_TEST_TIMEOUT_${tier}})
  endif()
  set(properties LABELS ${tier} TIMEOUT ${timeout})
  if(tier STREQUAL "fleet")
    list(APPEND properties RUN_SERIAL TRUE)
  endif()
  set(${out} ${properties} PARENT_SCOPE)
endfunction()

# One GoogleTest executable per concept; ctest sees each TEST as its own case, with the
# executable's tier. A test links only the libraries it names (LINK), so a test of the core
# builds without DDS.
# hmr_add_test(name sources... LINK libraries... LABEL tier [TIMEOUT seconds] [PROPERTIES ctest properties...])
function(hmr_add_test name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "LABEL;TIMEOUT" "LINK;PROPERTIES")
  if(NOT arg_LABEL)
    message(FATAL_ERROR "hmr_add_test(${name}): give its tier, LABEL one of ${HMR_TEST_TIER_NAMES}")
  endif()
  hmr_tier_properties(tier_properties ${name} ${arg_LABEL} "${arg_TIMEOUT}")
  add_executable(${name} ${arg_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE ${arg_LINK} GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE HMR_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
                                             HMR_DATA_DIR="${HMR_DATA_DIR}")
  hmr_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30 PROPERTIES ${tier_properties} ${arg_PROPERTIES})
endfunction()

# Every test process that starts others (or listens) takes a DDS domain and HTTP ports of its
# own from test_slot.hpp; with_test_slot hands them to a command that add_test() starts. The
# slots' own test starts a program on one (cat), so it is an integration test.
add_executable(with_test_slot with_test_slot.cpp)
hmr_warnings(with_test_slot)
hmr_add_test(test_test_slot test_slot_test.cpp LABEL integration)

# Map and planning
hmr_add_test(test_distance_table distance_table_test.cpp LINK hmr::core LABEL unit)
hmr_add_test(test_jump_point_search jump_point_search_test.cpp LINK hmr::core LABEL unit)
hmr_add_test(test_map map_test.cpp LINK hmr::core LABEL unit)

# Allocation core
hmr_add_test(test_fleet fleet_test.cpp LINK hmr::core LABEL unit)
hmr_add_test(test_energy energy_test.cpp LINK hmr::core LABEL unit)
hmr_add_test(test_request request_test.cpp LINK hmr::core LABEL unit)
hmr_add_test(test_stn stn_test.cpp LINK hmr::core LABEL unit)
hmr_add_test(test_planner planner_test.cpp LINK hmr::core LABEL unit)
hmr_add_test(test_travel_model travel_model_test.cpp LINK hmr::core LABEL unit)
hmr_add_test(test_waiting_places waiting_places_test.cpp LINK hmr::core LABEL unit)
hmr_add_test(test_bid bid_test.cpp LINK hmr::core LABEL unit)
hmr_add_test(test_bid_bounds bid_bounds_test.cpp LINK hmr::core LABEL unit)
hmr_add_test(test_auction auction_test.cpp LINK hmr::core LABEL unit)
hmr_add_test(test_execution execution_test.cpp LINK hmr::core LABEL unit)
hmr_add_test(test_scenario scenario_test.cpp LINK hmr::eval LABEL unit)
hmr_add_test(test_trace_check trace_check_test.cpp LINK hmr::eval LABEL unit)
hmr_add_test(test_fleet_simulator fleet_simulator_test.cpp LINK hmr::eval LABEL unit)
hmr_add_test(test_floor_model floor_model_test.cpp LINK hmr::eval LABEL unit)
hmr_add_test(test_allocators allocators_test.cpp LINK hmr::eval LABEL unit)
hmr_add_test(test_offline offline_allocator_test.cpp LINK hmr::eval LABEL unit)

# Robot agent
hmr_add_test(test_fleet_clock fleet_clock_test.cpp LINK hmr::dds LABEL unit)
hmr_add_test(test_msg_checks msg_checks_test.cpp LINK hmr::messages LABEL unit)
hmr_add_test(test_agent_core agent_core_test.cpp LINK hmr_agent hmr::eval LABEL unit)
hmr_add_test(test_agent_routing agent_routing_test.cpp LINK hmr_agent LABEL unit)

# Request server
find_package(SQLite3 REQUIRED)  # the store tests look into the database file themselves
foreach(suite lifecycle store service http operator)
  hmr_add_test(test_server_${suite} server_${suite}_test.cpp LINK hmr_server LABEL unit)
endforeach()
target_link_libraries(test_server_store PRIVATE SQLite::SQLite3)
hmr_add_test(test_metrics_promtool metrics_promtool_test.cpp LINK hmr_server LABEL integration)
# Starts the real executable, so it must be built first and its path compiled in.
hmr_add_test(test_server_executable server_executable_test.cpp LINK hmr_server LABEL integration)
target_compile_definitions(test_server_executable PRIVATE REQUEST_SERVER_EXE="$<TARGET_FILE:request_server>"
                           MAKE_BENCH_CERTS="${PROJECT_SOURCE_DIR}/deploy/tls/make-bench-certs.sh")
add_dependencies(test_server_executable request_server)
target_link_libraries(test_server_executable PRIVATE SQLite::SQLite3)  # holds the queue's write lock

# hmrctl, the API's command-line client (docs/operations.md): its tables and exit codes alone, and
# the real executable against the real server.
hmr_add_test(test_hmrctl_tables hmrctl_tables_test.cpp LINK hmr_ctl LABEL unit)
hmr_add_test(test_hmrctl hmrctl_test.cpp LINK nlohmann_json::nlohmann_json LABEL integration TIMEOUT 180)
target_compile_definitions(test_hmrctl PRIVATE HMRCTL_EXE="$<TARGET_FILE:hmrctl>"
                           REQUEST_SERVER_EXE="$<TARGET_FILE:request_server>"
                           MAKE_BENCH_CERTS="${PROJECT_SOURCE_DIR}/deploy/tls/make-bench-certs.sh"
                           HMR_TEST_RUN_DIR="${CMAKE_CURRENT_BINARY_DIR}/runs")
add_dependencies(test_hmrctl hmrctl request_server)

# DDS
hmr_add_test(test_dds dds_test.cpp LINK hmr::dds LABEL unit)
# DDS Security with the deploy script's credentials (it runs openssl): an integration test.
hmr_add_test(test_dds_security dds_security_test.cpp LINK hmr::dds LABEL integration TIMEOUT 180)
add_executable(dds_security_probe dds_security_probe.cpp)
target_link_libraries(dds_security_probe PRIVATE hmr::dds)
hmr_warnings(dds_security_probe)
add_dependencies(test_dds_security dds_security_probe)
target_compile_definitions(test_dds_security PRIVATE
                           MAKE_FLEET_CREDENTIALS="${PROJECT_SOURCE_DIR}/deploy/dds-security/make-fleet-credentials.sh"
                           DDS_SECURITY_PROBE="$<TARGET_FILE:dds_security_probe>")
# A process of the multi-process tests: joins a domain, waits to have seen its peers.
add_executable(dds_peer dds_peer.cpp)
target_link_libraries(dds_peer PRIVATE hmr::dds)
hmr_warnings(dds_peer)
hmr_add_test(test_dds_multiprocess dds_multiprocess_test.cpp LINK hmr::dds LABEL integration PROPERTIES RESOURCE_LOCK cores)
target_compile_definitions(test_dds_multiprocess PRIVATE HMR_DDS_PEER="$<TARGET_FILE:dds_peer>")
add_dependencies(test_dds_multiprocess dds_peer)

# World
foreach(suite body orca motion rules fleet recording replay snapshot)
  hmr_add_test(test_world_${suite} world_${suite}_test.cpp LINK hmr_world LABEL unit)
endforeach()
hmr_add_test(test_world_traffic world_traffic_test.cpp LINK hmr_world LABEL unit TIMEOUT 180)  # 80 robots, many seeds: 31 s
hmr_add_test(test_world_node world_node_test.cpp LINK hmr_world_node LABEL unit)

# Tools
hmr_add_test(test_command_line command_line_test.cpp LINK hmr::process LABEL unit)
hmr_add_test(test_service_manager service_manager_test.cpp LINK hmr::process LABEL unit)

# The executables themselves, as a user runs them.
add_test(NAME hmr_sim.prints_outcome COMMAND hmr_sim --requests 40 --seed 3)
set_tests_properties(hmr_sim.prints_outcome PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "requests +completed +rejected +total penalty +mean penalty +hard late\n +40 +[0-9]+ +[0-9]+ ")
add_test(NAME hmr_sim.runs_on_the_floor_model COMMAND hmr_sim --requests 40 --seed 3 --floor ${HMR_DATA_DIR}/config/floor-er-ua.json)
set_tests_properties(hmr_sim.runs_on_the_floor_model PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "execution on the floor model .*floor-er-ua.json.*\n +40 +[0-9]+ +[0-9]+ ")
# A fleet file is no floor model: the error names the field.
add_test(NAME hmr_sim.refuses_a_bad_floor_model COMMAND hmr_sim --floor ${HMR_DATA_DIR}/config/fleet-er-ua.json)
set_tests_properties(hmr_sim.refuses_a_bad_floor_model PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "hmr_sim: .*fleet-er-ua.json: award_delay_s: a number of seconds >= 0 is required")
# Agents' leg lines as robot_agent logs them (tests/data/floor-run: six legs of a live run, two
# out of a dock), by kind.
add_test(NAME hmr_fit_floor.fits_the_agents_legs
         COMMAND hmr_fit_floor ${CMAKE_CURRENT_SOURCE_DIR}/data/floor-run --out ${CMAKE_CURRENT_BINARY_DIR}/floor-run.json)
set_tests_properties(hmr_fit_floor.fits_the_agents_legs PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "floor-run: 6 legs, 0 awards.*CL0 +3 +1.16/1.41 +1.09/1.22 +1 +1.55/1.55 .*CL3 +1 .* 1 +0.71/0.71 .*written to")
add_test(NAME hmr_fit_floor.refuses_a_folder_without_runs COMMAND hmr_fit_floor ${CMAKE_CURRENT_SOURCE_DIR} --out x.json)
set_tests_properties(hmr_fit_floor.refuses_a_folder_without_runs PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "holds no run folder")
add_test(NAME hmr_sim.runs_a_baseline COMMAND hmr_sim --requests 40 --seed 3 --allocator ga-mr)
set_tests_properties(hmr_sim.runs_a_baseline PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "allocator ga-mr:.*requests +completed +rejected +total penalty +mean penalty +hard late\n +40 +[0-9]+ +[0-9]+ ")
add_test(NAME hmr_sim.refuses_bad_options COMMAND hmr_sim --deadlines 3E)
set_tests_properties(hmr_sim.refuses_bad_options PROPERTIES LABELS integration WILL_FAIL TRUE)
add_test(NAME hmr_sim.reports_a_bad_fleet COMMAND hmr_sim --fleet ${CMAKE_CURRENT_SOURCE_DIR}/data/tiny.map)
set_tests_properties(hmr_sim.reports_a_bad_fleet PROPERTIES LABELS integration PASS_REGULAR_EXPRESSION "is not valid JSON")
add_test(NAME hmr_map.summarises_the_hospital COMMAND hmr_map ${HMR_DATA_DIR}/maps/hospital.map)
set_tests_properties(hmr_map.summarises_the_hospital PROPERTIES LABELS integration PASS_REGULAR_EXPRESSION "21 service locations, 3 docks")
# Nothing answers on this test slot's port: hmr_load waits --up-timeout for the fleet, then says
# so (exit 1).
add_test(NAME hmr_load.gives_up_on_a_fleet_that_is_not_up
         COMMAND with_test_slot $<TARGET_FILE:hmr_load> --server http://127.0.0.1:{port} --wait-robots 1 --up-timeout 1)
set_tests_properties(hmr_load.gives_up_on_a_fleet_that_is_not_up PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "hmr_load: the fleet is not up after 1 s \\(0 of 1 robots seen; --up-timeout\\)")
# A live 80-robot run's world log (seed 2) in which eight robots sent to Washroom1 jammed for good in
# the small room; replayed, the world now resolves it, and reports short stalls when asked to.
add_test(NAME sim_world.replay_resolves_the_washroom_jam
         COMMAND sim_world --replay ${CMAKE_CURRENT_SOURCE_DIR}/data/washroom1-jam.world.jsonl --replay-extra-s 300)
set_tests_properties(sim_world.replay_resolves_the_washroom_jam PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "replay over at t=[0-9.]+ s: 0 stalls, 0 commands unfinished")
add_test(NAME sim_world.replay_reports_stalls
         COMMAND sim_world --replay ${CMAKE_CURRENT_SOURCE_DIR}/data/washroom1-jam.world.jsonl --stall-report-s 3)
set_tests_properties(sim_world.replay_reports_stalls PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "t=[0-9.]+ s R[0-9]_[0-9]+ has not got closer to its goal for 3 s: command [0-9]+ \\(follow, [0-9.]+ m left\\)")
# A recording names the fleet and map files relative to itself, whatever the recorder's working
# folder (hmr_fleet's runs passed hmr-run/fleet.json): replayed from another folder, it finds them.
add_test(NAME sim_world.recording_replays_from_another_folder
         COMMAND with_test_slot sh -c "rm -rf ${CMAKE_CURRENT_BINARY_DIR}/recorded && mkdir ${CMAKE_CURRENT_BINARY_DIR}/recorded && cd ${PROJECT_SOURCE_DIR} && timeout -s INT 3 $<TARGET_FILE:sim_world> --insecure --domain {domain} --fleet deploy/config/fleet-er-ua.json --map deploy/maps/hospital.map --record ${CMAKE_CURRENT_BINARY_DIR}/recorded/world.jsonl; cd / && $<TARGET_FILE:sim_world> --replay ${CMAKE_CURRENT_BINARY_DIR}/recorded/world.jsonl --replay-extra-s 1")
set_tests_properties(sim_world.recording_replays_from_another_folder PROPERTIES LABELS integration TIMEOUT 60
  PASS_REGULAR_EXPRESSION "replay over at t=[0-9.]+ s: 0 stalls")
add_test(NAME sim_world.replay_refuses_a_missing_log COMMAND sim_world --replay ${CMAKE_CURRENT_BINARY_DIR}/no-such-log.jsonl)
set_tests_properties(sim_world.replay_refuses_a_missing_log PROPERTIES LABELS integration PASS_REGULAR_EXPRESSION "cannot read .*no-such-log.jsonl")

# DDS Security by default: a fleet process joins the domain plain only when told --insecure; with
# neither that nor --dds-security DIR it says what it needs (and exits 2).
set(dds_choice_args_robot_agent --robot R0_0)
foreach(process robot_agent request_server sim_world)
  add_test(NAME ${process}.joins_dds_only_secured_or_told_insecure COMMAND ${process} ${dds_choice_args_${process}})
  set_tests_properties(${process}.joins_dds_only_secured_or_told_insecure PROPERTIES LABELS integration
    PASS_REGULAR_EXPRESSION "give --dds-security DIR \\(the fleet's DDS Security credentials, docs/security.md\\) or, to join the domain with plain DDS, --insecure")
endforeach()

# The layers' boundary: the allocation core builds alone with Cyclone DDS unfindable and its
# headers shadowed by failing ones, and a program on it links no DDS library. A build with -j2 of
# its own: both cores, 57 s beside the others and 180 s on a busy machine.
add_test(NAME layers.core_builds_without_dds
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/layers/core_builds_without_dds.sh ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/core-alone ${HMR_DATA_DIR})
set_tests_properties(layers.core_builds_without_dds PROPERTIES LABELS integration TIMEOUT 600 RESOURCE_LOCK cores
  PASS_REGULAR_EXPRESSION "the core builds without Cyclone DDS and links no DDS library")

# Installing for systemd (deploy/CMakeLists.txt, docs/deployment.md).
add_test(NAME install.gives_consistent_systemd_units
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/install-root)
set_tests_properties(install.gives_consistent_systemd_units PROPERTIES LABELS integration PASS_REGULAR_EXPRESSION "units and env file consistent")

# The systemd units under a real systemd: a container with systemd as PID 1 and this build
# installed (deploy/systemd/container-test.sh, docs/deployment.md). Needs Docker: skipped (77)
# without. Builds its images from Debian's packages: the first run also the base image.
add_test(NAME systemd.units_supervise_the_fleet
         COMMAND ${PROJECT_SOURCE_DIR}/deploy/systemd/container-test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(systemd.units_supervise_the_fleet PROPERTIES LABELS fleet TIMEOUT 900 SKIP_RETURN_CODE 77)

# The checked-in compose file is deploy/compose/generate.sh's output (the docker-compose
# integration test itself, deploy/compose/integration-test.sh, needs Docker: not part of ctest).
add_test(NAME compose.file_is_the_generators_output
         COMMAND bash -c "\"$0\" --robots-per-class 2 | diff -u \"$1\" -"
                 ${PROJECT_SOURCE_DIR}/deploy/compose/generate.sh ${PROJECT_SOURCE_DIR}/deploy/compose/docker-compose.yml)
set_tests_properties(compose.file_is_the_generators_output PROPERTIES LABELS integration)

# The whole fleet: the real executables over DDS and HTTP. A small fleet at x20 (12-15 s); the
# timeout leaves room for the test's own deadlines (up to 300 s), which say more when they pass.
pkg_check_modules(TEST_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
hmr_add_test(test_fleet_integration fleet_integration_test.cpp LINK hmr::dds PkgConfig::TEST_HTTPLIB
             LABEL integration TIMEOUT 300 PROPERTIES RESOURCE_LOCK cores)
target_compile_definitions(test_fleet_integration PRIVATE HMR_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
                                                          HMR_TEST_RUN_DIR="${CMAKE_CURRENT_BINARY_DIR}/runs")
add_dependencies(test_fleet_integration sim_world request_server robot_agent)
# The dashboard in headless chromium (Debian's package) against a small live fleet.
hmr_add_test(test_dashboard_browser dashboard_browser_test.cpp LINK hmr::dds PkgConfig::TEST_HTTPLIB
             LABEL integration TIMEOUT 300 PROPERTIES RESOURCE_LOCK cores)
target_compile_definitions(test_dashboard_browser PRIVATE HMR_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
                                                          HMR_TEST_RUN_DIR="${CMAKE_CURRENT_BINARY_DIR}/runs")
add_dependencies(test_dashboard_browser sim_world request_server robot_agent)
# The API contract (docs/openapi.json) against the real server and a small live fleet.
add_test(NAME openapi.every_answer_matches_the_contract
         COMMAND with_test_slot python3 ${CMAKE_CURRENT_SOURCE_DIR}/openapi_contract_test.py
                 --bin ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} --data ${HMR_DATA_DIR} --spec ${PROJECT_SOURCE_DIR}/docs/openapi.json
                 --port {port} --domain {domain} --work ${CMAKE_CURRENT_BINARY_DIR}/runs/openapi_contract)
hmr_tier_properties(contract_properties openapi.every_answer_matches_the_contract integration 300)
set_tests_properties(openapi.every_answer_matches_the_contract PROPERTIES ${contract_properties} RESOURCE_LOCK cores)
# The release path across processes: the agents and the server, with the test as the world.
hmr_add_test(test_fleet_release fleet_release_test.cpp LINK hmr::dds PkgConfig::TEST_HTTPLIB
             LABEL integration TIMEOUT 300 PROPERTIES RESOURCE_LOCK cores)
target_compile_definitions(test_fleet_release PRIVATE HMR_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
                                                      HMR_TEST_RUN_DIR="${CMAKE_CURRENT_BINARY_DIR}/runs")
add_dependencies(test_fleet_release request_server robot_agent)
# Faults across the processes, with the test on the fleet's topics (issue 14, item 8).
hmr_add_test(test_fleet_faults fleet_faults_test.cpp LINK hmr::dds PkgConfig::TEST_HTTPLIB
             LABEL integration TIMEOUT 420 PROPERTIES RESOURCE_LOCK cores)
target_compile_definitions(test_fleet_faults PRIVATE HMR_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
                                                     HMR_TEST_RUN_DIR="${CMAKE_CURRENT_BINARY_DIR}/runs"
                                                     HMR_SPLIT_NETWORK="${CMAKE_CURRENT_SOURCE_DIR}/faults/split_network.sh")
add_dependencies(test_fleet_faults sim_world request_server robot_agent)
# The distributed fleet against the in-process simulator on one scenario (issue 4's cross-check).
hmr_add_test(test_fleet_crosscheck fleet_crosscheck_test.cpp LINK hmr::eval PkgConfig::TEST_HTTPLIB LABEL fleet)
target_compile_definitions(test_fleet_crosscheck PRIVATE HMR_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
                                                          HMR_TEST_RUN_DIR="${CMAKE_CURRENT_BINARY_DIR}/runs")
add_dependencies(test_fleet_crosscheck sim_world request_server robot_agent hmr_load)
# The fleet under stress: the whole 80-robot fleet, concurrent auctions, a request server crash,
# bad input. Alone (the fleet tier): the whole fleet takes the machine, and the others are timed
# against the fleet's clock. The whole fleet takes 153 s; 900 s for a slower machine.
hmr_add_test(test_fleet_resilience fleet_resilience_test.cpp LINK hmr::core PkgConfig::TEST_HTTPLIB LABEL fleet TIMEOUT 900)
target_compile_definitions(test_fleet_resilience PRIVATE HMR_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
                                                         HMR_TEST_RUN_DIR="${CMAKE_CURRENT_BINARY_DIR}/runs")
add_dependencies(test_fleet_resilience sim_world request_server robot_agent hmr_load)

# Experiment study (issue 4, docs/results.md): statistics, results CSV, grid, report tables.
hmr_add_test(test_statistics statistics_test.cpp LINK hmr_study LABEL unit)
hmr_add_test(test_study study_test.cpp LINK hmr_study hmr_plot LABEL unit)
# hmr_experiment and hmr_report as a user runs them.
hmr_add_test(test_experiment experiment_executable_test.cpp LINK hmr_study LABEL integration)
target_compile_definitions(test_experiment PRIVATE HMR_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
                                                   HMR_TEST_RUN_DIR="${CMAKE_CURRENT_BINARY_DIR}/runs")
add_dependencies(test_experiment hmr_experiment hmr_report)

# Keep last. The tests added with add_test() above name their tier in LABELS; here each is checked
# to have exactly one and gets the tier's properties (hmr_add_test's tests get them on discovery).
get_property(plain_tests DIRECTORY PROPERTY TESTS)
foreach(test IN LISTS plain_tests)
  get_test_property(${test} LABELS labels)
  set(tiers ${labels})
  list(JOIN HMR_TEST_TIERS "|" tier_names)
  list(FILTER tiers INCLUDE REGEX "^(${tier_names})$")
  list(LENGTH tiers tier_count)
  if(NOT tier_count EQUAL 1)
    message(FATAL_ERROR "test ${test} has labels '${labels}': give it exactly one tier of ${HMR_TEST_TIER_NAMES} (LABELS)")
  endif()
  get_test_property(${test} TIMEOUT timeout)
  if(NOT timeout)
    set(timeout "")
  endif()
  hmr_tier_properties(properties ${test} ${tiers} "${timeout}")
  set_tests_properties(${test} PROPERTIES ${properties})
endforeach()
