# The evaluation (hmr/eval/*.hpp): the in-process fleet simulator, the allocation policies it
# asks (hmr-odta, hmr-odta+ and the baselines), the offline reference, the paper's generated
# scenarios and the simulation's lifecycle trace. On the core only; experiments/ builds the
# study and the tools on it.
add_library(hmr_eval STATIC
  src/scenario.cpp
  src/fleet_simulator.cpp
  src/floor_model.cpp
  src/allocation_policies.cpp
  src/allocators.cpp
  src/offline_allocator.cpp
  src/simulation_trace.cpp
  src/trace_check.cpp
)
add_library(hmr::eval ALIAS hmr_eval)
target_include_directories(hmr_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hmr_eval PUBLIC hmr::core)
hmr_warnings(hmr_eval)
