# The fleet's messages (hmr/msg/*.hpp) as plain C++ values, one struct per IDL type with its
# member list (the one list of topic types is HMR_MESSAGE_TOPICS), using the core's enums, and
# the conversion of requests to and from the core's types. No middleware: the agent's protocol core and the
# request server's lifecycle speak messages without linking DDS.
add_library(hmr_messages STATIC src/request_messages.cpp src/checks.cpp)
add_library(hmr::messages ALIAS hmr_messages)
target_include_directories(hmr_messages PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hmr_messages PUBLIC hmr::core)
hmr_warnings(hmr_messages)
