// The API contract, docs/openapi.json, compiled in (request_server/CMakeLists.txt): served at
// /api/v1/openapi.json byte for byte as kept in the repository.
#pragma once

namespace hmr::server {
extern const char* const kOpenApiDocument;
}
