# Map inspection and conversion (docs/map.md).
add_executable(hmr_map hmr_map.cpp)
target_link_libraries(hmr_map PRIVATE hmr::common)
hmr_warnings(hmr_map)

# The allocation core in process on a fleet and a request stream (README command 1 for now).
add_executable(hmr_sim hmr_sim.cpp)
target_link_libraries(hmr_sim PRIVATE hmr::common)
hmr_warnings(hmr_sim)

# Plays a scenario against a running request server over HTTP, as handheld devices would.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
add_executable(hmr_load hmr_load.cpp)
target_link_libraries(hmr_load PRIVATE hmr::common PkgConfig::HTTPLIB)
hmr_warnings(hmr_load)

# The whole fleet on this machine, each part its own process (README command 1).
add_executable(hmr_fleet hmr_fleet.cpp)
target_link_libraries(hmr_fleet PRIVATE hmr::common)
hmr_warnings(hmr_fleet)
