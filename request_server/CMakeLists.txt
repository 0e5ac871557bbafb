# The request server: users' HTTP interface, durable global queue (SQLite), request lifecycle
# and trace. Talks to the robots only through hmr::server::FleetLink (docs/http_api.md).
find_package(SQLite3 REQUIRED)
# A prefix of our own: another directory may import cpp-httplib under the plain name.
pkg_check_modules(HMR_SERVER_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(Threads REQUIRED)
# Tokens' hashes, random secrets and constant-time comparison (libcrypto); cpp-httplib's TLS.
find_package(OpenSSL REQUIRED)

# The API contract is docs/openapi.json; compiled in, it is served as kept (a change to it
# re-runs CMake).
set(HMR_OPENAPI_JSON ${PROJECT_SOURCE_DIR}/docs/openapi.json)
file(READ ${HMR_OPENAPI_JSON} HMR_OPENAPI_TEXT)
configure_file(src/openapi.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/openapi.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${HMR_OPENAPI_JSON})

add_library(hmr_server STATIC
  src/sqlite_statement.cpp
  src/access.cpp
  src/lifecycle.cpp
  src/request_store.cpp
  src/trace_file.cpp
  src/fleet_link.cpp
  src/request_service.cpp
  src/connection_pool.cpp
  src/event_stream.cpp
  src/metrics.cpp
  src/http_server.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/openapi.cpp
)
target_include_directories(hmr_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# cpp-httplib is public: its compile definitions (OpenSSL, zlib, brotli) change class layouts,
# so every user of the header must see the same ones; tests use its client.
target_link_libraries(hmr_server
  PUBLIC hmr::core PkgConfig::HMR_SERVER_HTTPLIB Threads::Threads
  PRIVATE SQLite::SQLite3 OpenSSL::SSL OpenSSL::Crypto)
hmr_warnings(hmr_server)

# The FleetLink over DDS: apart, so the server's tests run its lifecycle, store and HTTP API
# without middleware.
add_library(hmr_server_dds STATIC src/dds_fleet_link.cpp)
target_link_libraries(hmr_server_dds PUBLIC hmr_server hmr::dds)
hmr_warnings(hmr_server_dds)

add_executable(request_server main.cpp)
target_link_libraries(request_server PRIVATE hmr_server_dds hmr::process)
hmr_warnings(request_server)

# The API's command-line client.
add_subdirectory(hmrctl)
