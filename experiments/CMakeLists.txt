# Map inspection and conversion (docs/map.md).
add_executable(hmr_map hmr_map.cpp)
target_link_libraries(hmr_map PRIVATE hmr::core hmr::process)
hmr_warnings(hmr_map)

# The allocation core in process on a fleet and a request stream, under any allocator.
add_executable(hmr_sim hmr_sim.cpp)
target_link_libraries(hmr_sim PRIVATE hmr::eval hmr::process)
hmr_warnings(hmr_sim)

# Plays a scenario against a running request server over HTTP, as handheld devices would.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
add_executable(hmr_load hmr_load.cpp)
target_link_libraries(hmr_load PRIVATE hmr::eval hmr::process PkgConfig::HTTPLIB)
hmr_warnings(hmr_load)

# Starts and stops the fleet's processes on this machine: shared by hmr_fleet and
# hmr_latency_benchmark (tests/benchmarks), so both bring the fleet up the same way.
add_library(hmr_fleet_launcher STATIC fleet_launcher.cpp)
target_include_directories(hmr_fleet_launcher PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# hmr_server for its TokenStore: the launcher issues its run's token as `request_server token add` does.
target_link_libraries(hmr_fleet_launcher PUBLIC hmr::core hmr::process PRIVATE hmr_server)
hmr_warnings(hmr_fleet_launcher)

# The whole fleet on this machine, each part its own process (README command 1).
add_executable(hmr_fleet hmr_fleet.cpp)
target_link_libraries(hmr_fleet PRIVATE hmr_fleet_launcher)
hmr_warnings(hmr_fleet)

# The experiment study (issue 4, docs/results.md): the grid runner, the results CSV and the
# report's statistics, pure C++ and unit-tested; plots are a separate library over cairo.
add_library(hmr_study STATIC study/text_lists.cpp study/results_csv.cpp study/experiment_grid.cpp
                             study/statistics.cpp study/report.cpp)
target_include_directories(hmr_study PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hmr_study PUBLIC hmr::eval)
hmr_warnings(hmr_study)

pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
add_library(hmr_plot STATIC study/plot.cpp)
target_include_directories(hmr_plot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hmr_plot PRIVATE PkgConfig::CAIRO)
hmr_warnings(hmr_plot)

add_executable(hmr_experiment hmr_experiment.cpp)
target_link_libraries(hmr_experiment PRIVATE hmr_study hmr::process)
hmr_warnings(hmr_experiment)

add_executable(hmr_report hmr_report.cpp)
target_link_libraries(hmr_report PRIVATE hmr_study hmr_plot hmr::process)
hmr_warnings(hmr_report)

# Fits the floor model hmr_sim --floor runs on from live runs' folders (docs/model.md).
find_package(SQLite3 REQUIRED)
add_executable(hmr_fit_floor hmr_fit_floor.cpp)
target_link_libraries(hmr_fit_floor PRIVATE hmr::eval hmr::process SQLite::SQLite3)
hmr_warnings(hmr_fit_floor)
