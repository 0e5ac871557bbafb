# The robot agent: its protocol core is a library on the core and the messages only, so tests
# drive it without DDS.
add_library(hmr_agent STATIC src/agent_core.cpp)
target_include_directories(hmr_agent PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hmr_agent PUBLIC hmr::core hmr::messages)
hmr_warnings(hmr_agent)

add_executable(robot_agent main.cpp)
target_link_libraries(robot_agent PRIVATE hmr_agent hmr::dds hmr::process)
hmr_warnings(robot_agent)
