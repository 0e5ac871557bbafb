// A scenario file (docs/scenario.md), validated as the request server would validate each request.
#include <nlohmann/json.hpp>

#include "fuzz_support.hpp"
#include "hmr/eval/scenario.hpp"
#include "hmr/validation.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const nlohmann::json doc = nlohmann::json::parse(data, data + size, nullptr, false);
  if (doc.is_discarded()) return 0;
  try {
    (void)hmr::scenario_from_json(doc, hmr::fuzz::fleet(), hmr::fuzz::map().distances(), "fuzz");
  } catch (const hmr::ValidationError&) {
  }
  return 0;
}
