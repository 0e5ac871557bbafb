// A request body as a handheld POSTs it (request_server: nlohmann::json, then parse_request):
// any bytes either parse to a request every rule accepts or are refused with ValidationError.
#include <nlohmann/json.hpp>

#include "fuzz_support.hpp"
#include "hmr/request.hpp"
#include "hmr/validation.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const nlohmann::json body = nlohmann::json::parse(data, data + size, nullptr, false);
  if (body.is_discarded()) return 0;  // the server answers "invalid JSON" before parse_request
  try {
    const hmr::ServiceRequest r = hmr::parse_request(body, 1, 1000, hmr::fuzz::fleet(), hmr::fuzz::map().distances());
    if (!(r.earliest >= r.arrival && r.deadline > r.earliest && r.demand_kg >= 0)) __builtin_trap();
  } catch (const hmr::ValidationError&) {
  }
  return 0;
}
