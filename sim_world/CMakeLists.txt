# The simulated world's physics (docs/world.md): unicycle bodies, path following, ORCA collision
# avoidance adapted to non-holonomic robots, walls, deadlock resolution, energy and charging.
# A pure library (no DDS, clock or threads), with the command log, its replay and the stall
# reports: the sim_world process wraps it, and nothing else in the project may depend on it,
# since real robots replace it.
add_library(hmr_world STATIC
  src/body.cpp
  src/nonholonomic.cpp
  src/orca.cpp
  src/walls.cpp
  src/path_follower.cpp
  src/lanes.cpp
  src/energy_meter.cpp
  src/docks.cpp
  src/routes.cpp
  src/docking.cpp
  src/guidance.cpp
  src/deadlocks.cpp
  src/traffic.cpp
  src/world.cpp
  src/recording.cpp
  src/stall_watch.cpp
  src/replay.cpp
  src/snapshot.cpp
)
add_library(hmr::world ALIAS hmr_world)
target_include_directories(hmr_world PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hmr_world PUBLIC hmr::core)
hmr_warnings(hmr_world)

# The world as a DDS node (world_node.hpp): kept apart, so that hmr_world links no middleware.
add_library(hmr_world_node STATIC
  src/motion_command.cpp
  src/world_node.cpp
)
add_library(hmr::world_node ALIAS hmr_world_node)
# hmr::process: journald's log priorities (service_manager.hpp).
target_link_libraries(hmr_world_node PUBLIC hmr_world hmr::dds PRIVATE hmr::process)
hmr_warnings(hmr_world_node)

# The process (sim_world --help): options, then the node or a replay.
add_executable(sim_world main.cpp)
target_link_libraries(sim_world PRIVATE hmr_world_node hmr::process)
hmr_warnings(sim_world)
