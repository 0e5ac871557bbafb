// A fleet file (Fleet::from_json, then the check against the map every process runs).
#include <nlohmann/json.hpp>

#include "fuzz_support.hpp"
#include "hmr/validation.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const nlohmann::json doc = nlohmann::json::parse(data, data + size, nullptr, false);
  if (doc.is_discarded()) return 0;
  try {
    const hmr::Fleet fleet = hmr::Fleet::from_json(doc, "fuzz");
    fleet.check_against(hmr::fuzz::map().distances(), "fuzz");
  } catch (const hmr::ValidationError&) {
  }
  return 0;
}
