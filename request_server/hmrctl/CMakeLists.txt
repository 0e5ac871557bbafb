# hmrctl: a command-line client of the request server's HTTP API (docs/operations.md). The
# calls and the tables are a library of their own, so the tables are tested without a server.
add_library(hmr_ctl STATIC src/api.cpp src/tables.cpp)
target_include_directories(hmr_ctl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# cpp-httplib as the server has it (its OpenSSL support: https:// servers); hmr::core for RobotId.
target_link_libraries(hmr_ctl PUBLIC nlohmann_json::nlohmann_json PRIVATE hmr::core PkgConfig::HMR_SERVER_HTTPLIB
                                                                          OpenSSL::SSL OpenSSL::Crypto)
hmr_warnings(hmr_ctl)

add_executable(hmrctl main.cpp)
target_link_libraries(hmrctl PRIVATE hmr_ctl hmr::process)
hmr_warnings(hmrctl)
