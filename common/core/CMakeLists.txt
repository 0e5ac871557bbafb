# The allocation core (hmr/*.hpp): pure C++ on Eigen, OctoMap and nlohmann-json (yaml-cpp,
# privately, reads ROS map_server maps). No DDS, HTTP, threads or clock, so the agent, the tests
# and the experiment runner run the same code; tests/CMakeLists.txt checks that it builds
# without Cyclone DDS on its include path and links no DDS library.
add_library(hmr_core STATIC
  src/distance_table.cpp
  src/jump_point_search.cpp
  src/map.cpp
  src/occupancy_grid.cpp
  src/validation.cpp
  src/fleet.cpp
  src/energy.cpp
  src/request.cpp
  src/stn.cpp
  src/schedule.cpp
  src/planner.cpp
  src/bid.cpp
  src/bid_bounds.cpp
  src/auction.cpp
  src/execution.cpp
  src/trace.cpp
  src/travel_model.cpp
  src/waiting_places.cpp
)
add_library(hmr::core ALIAS hmr_core)
target_include_directories(hmr_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hmr_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json octomap octomath
  PRIVATE PkgConfig::YAMLCPP)
hmr_warnings(hmr_core)
