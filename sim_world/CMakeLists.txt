# The simulated world's physics (docs/world.md): unicycle bodies, path following, ORCA collision
# avoidance adapted to non-holonomic robots, walls, deadlock resolution, energy and charging.
# A pure library (no DDS, clock or threads): the sim_world process wraps it, and nothing else in
# the project may depend on it, since real robots replace it.
add_library(hmr_world STATIC
  src/body.cpp
  src/nonholonomic.cpp
  src/orca.cpp
  src/walls.cpp
  src/path_follower.cpp
  src/lanes.cpp
  src/energy_meter.cpp
  src/docks.cpp
  src/world.cpp
  src/recording.cpp
)
add_library(hmr::world ALIAS hmr_world)
target_include_directories(hmr_world PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hmr_world PUBLIC hmr::core)
hmr_warnings(hmr_world)

# The world as a process over DDS (sim_world --help).
add_executable(sim_world main.cpp)
target_link_libraries(sim_world PRIVATE hmr_world hmr::dds hmr::process)
hmr_warnings(sim_world)
