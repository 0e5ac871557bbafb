// A ROS map_server map: its YAML, its PGM image and the side JSON of named points, as three
// parts of one input (separated by "\n--\n"), written to files and loaded as Map::load does.
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("hmr-fuzz-ros-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  hmr::fuzz::Input input(data, size);
  std::ofstream(dir / "map.yaml", std::ios::binary) << input.part();
  std::ofstream(dir / "map.pgm", std::ios::binary) << input.part();
  std::ofstream(dir / "map.locations.json", std::ios::binary) << input.part();
  try {
    (void)hmr::Map::load(dir / "map.yaml");
  } catch (const hmr::MapError&) {
  }
  return 0;
}
