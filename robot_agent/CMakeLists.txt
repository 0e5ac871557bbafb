# The robot agent: its protocol core and its routing are a library on the core and the messages
# only, so tests drive them without DDS.
add_library(hmr_agent STATIC src/agent_core.cpp src/routing.cpp)
target_include_directories(hmr_agent PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hmr_agent PUBLIC hmr::core hmr::messages)
hmr_warnings(hmr_agent)

# The agent's DDS node: its readers, writers, clock and threads around the core.
add_library(hmr_agent_node STATIC src/agent_node.cpp)
# hmr::process: journald's log priorities (service_manager.hpp).
target_link_libraries(hmr_agent_node PUBLIC hmr_agent hmr::dds PRIVATE hmr::process)
hmr_warnings(hmr_agent_node)

add_executable(robot_agent main.cpp)
target_link_libraries(robot_agent PRIVATE hmr_agent_node hmr::process)
hmr_warnings(robot_agent)
