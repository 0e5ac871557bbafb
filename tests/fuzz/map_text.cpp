// A map in our text format (docs/map.md): loaded, distances computed, or refused with MapError.
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const hmr::Map map = hmr::Map::from_text(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz");
    (void)map.distances();
  } catch (const hmr::MapError&) {
  }
  return 0;
}
