# Benchmarks print figures; they are not part of the test suite (README names the commands).
add_executable(hmr_bid_benchmark bid_benchmark.cpp)
target_link_libraries(hmr_bid_benchmark PRIVATE hmr::core hmr::process)
hmr_warnings(hmr_bid_benchmark)

# Allocation latency, throughput and agent memory of the whole fleet as separate processes: it
# starts them itself (hmr_fleet's launcher), so they are built with it.
pkg_check_modules(BENCHMARK_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
add_executable(hmr_latency_benchmark latency_benchmark.cpp)
target_link_libraries(hmr_latency_benchmark PRIVATE hmr_fleet_launcher hmr::dds hmr::process PkgConfig::BENCHMARK_HTTPLIB)
hmr_warnings(hmr_latency_benchmark)
add_dependencies(hmr_latency_benchmark sim_world request_server robot_agent)

# The clairvoyant reference against hmr-odta: outcome and planning time.
add_executable(hmr_offline_benchmark offline_benchmark.cpp)
target_link_libraries(hmr_offline_benchmark PRIVATE hmr::eval hmr::process)
hmr_warnings(hmr_offline_benchmark)

# The live fleet against the in-process allocator on README command 1's scenario, per fleet and
# seed (a script over hmr_fleet, which its run needs built).
configure_file(promise_benchmark.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/hmr_promise_benchmark COPYONLY)

# How fast the world's bodies drive the planner's legs, alone and in the fleet's traffic.
add_executable(hmr_world_legs_benchmark world_legs_benchmark.cpp)
target_link_libraries(hmr_world_legs_benchmark PRIVATE hmr::world hmr::process)
hmr_warnings(hmr_world_legs_benchmark)

# The live fleet over two simulated hours: memory flat, nothing unresolved (a script over
# hmr_fleet, which its run needs built).
configure_file(soak_benchmark.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/hmr_soak_benchmark COPYONLY)
