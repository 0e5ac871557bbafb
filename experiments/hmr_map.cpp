// hmr_map: inspect and convert hospital maps (hmr_map --help).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include <octomap/OcTree.h>

#include "hmr/map.hpp"
#include "hmr/process/command_line.hpp"

namespace {

std::string meters_text(double m) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(1) << m;
  return s.str();
}

void print_summary(const hmr::Map& map, const std::filesystem::path& file, double load_ms) {
  const hmr::OccupancyGrid& g = map.grid();
  const hmr::DistanceTable& d = map.distances();
  const std::size_t cells = static_cast<std::size_t>(g.width()) * static_cast<std::size_t>(g.height());
  std::vector<std::string> dock_names;
  for (hmr::LocationId id : d.docks()) dock_names.push_back(d.name(id));
  hmr::LocationId far_a = 0, far_b = 0;
  for (hmr::LocationId a = 0; a < d.size(); ++a)
    for (hmr::LocationId b = a + 1; b < d.size(); ++b)
      if (d.meters(a, b) > d.meters(far_a, far_b)) far_a = a, far_b = b;

  std::cout << "map " << map.name() << " (" << file.string() << ")\n"
            << "  grid       " << g.width() << " x " << g.height() << " cells, " << g.resolution() << " m/cell = "
            << g.width() * g.resolution() << " x " << g.height() * g.resolution() << " m, origin (" << g.origin().x()
            << ", " << g.origin().y() << ")\n"
            << "  free floor " << g.free_count() << " of " << cells << " cells\n"
            << "  locations  " << d.size() << " named points: " << d.size() - d.docks().size()
            << " service locations, " << d.docks().size() << " docks (";
  for (std::size_t i = 0; i < dock_names.size(); ++i) std::cout << (i ? ", " : "") << dock_names[i];
  std::cout << ")\n"
            << "  distances  " << d.size() * (d.size() - 1) / 2 << " pairs, longest " << meters_text(d.meters(far_a, far_b))
            << " m (" << d.name(far_a) << " - " << d.name(far_b) << "); loaded and computed in " << std::fixed
            << std::setprecision(1) << load_ms << " ms\n";
  std::cout.unsetf(std::ios::fixed);
}

void print_table(const hmr::DistanceTable& d) {
  std::size_t name_width = 0;
  for (hmr::LocationId i = 0; i < d.size(); ++i) name_width = std::max(name_width, d.name(i).size());
  std::cout << "\ndistances in metres\n" << std::string(name_width, ' ');
  std::vector<std::size_t> widths;
  for (hmr::LocationId j = 0; j < d.size(); ++j) {
    widths.push_back(std::max<std::size_t>(d.name(j).size(), 5) + 2);
    std::cout << std::setw(static_cast<int>(widths.back())) << d.name(j);
  }
  std::cout << '\n';
  for (hmr::LocationId i = 0; i < d.size(); ++i) {
    std::cout << std::left << std::setw(static_cast<int>(name_width)) << d.name(i) << std::right;
    for (hmr::LocationId j = 0; j < d.size(); ++j)
      std::cout << std::setw(static_cast<int>(widths[j])) << meters_text(d.meters(i, j));
    std::cout << '\n';
  }
}

// Each cell becomes a scale x scale block; named points are filled squares inset by a border so
// neighbouring points stay distinguishable.
void render(const hmr::Map& map, const std::filesystem::path& file, int scale) {
  struct Rgb {
    unsigned char r, g, b;
  };
  const Rgb wall{40, 40, 40}, floor{255, 255, 255}, service{220, 40, 40}, dock{30, 160, 60};
  const hmr::OccupancyGrid& g = map.grid();
  const int w = g.width() * scale;
  const int h = g.height() * scale;
  std::vector<Rgb> px(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
  const auto fill = [&](hmr::GridCell c, int inset, Rgb color) {
    const int top = (g.height() - 1 - c.row) * scale;  // image rows run from the top of the map
    for (int y = top + inset; y < top + scale - inset; ++y)
      for (int x = c.col * scale + inset; x < (c.col + 1) * scale - inset; ++x)
        px[static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x)] = color;
  };
  for (int row = 0; row < g.height(); ++row)
    for (int col = 0; col < g.width(); ++col) fill({col, row}, 0, g.free({col, row}) ? floor : wall);
  for (const hmr::NamedLocation& l : map.locations())
    fill(l.cell, scale / 8, l.kind == hmr::LocationKind::dock ? dock : service);

  const bool gray = file.extension() == ".pgm";
  std::ofstream out(file, std::ios::binary);
  out << (gray ? "P5\n" : "P6\n") << "# hmr-fleet map " << map.name() << "\n" << w << " " << h << "\n255\n";
  for (const Rgb& p : px) {
    if (gray) {
      out.put(static_cast<char>((p.r * 299 + p.g * 587 + p.b * 114) / 1000));
    } else {
      out.put(static_cast<char>(p.r)).put(static_cast<char>(p.g)).put(static_cast<char>(p.b));
    }
  }
  if (!out.flush()) throw hmr::MapError(file.string() + ": cannot write the image");
}

}  // namespace

int main(int argc, char** argv) {
  std::string map_file, octree, export_ros, render_file;
  bool table = false;
  std::uint64_t scale = 8;
  hmr::CommandLine cli("hmr_map",
                       "Loads a map (.map: hmr-fleet text format, .yaml: ROS map_server map with a\n"
                       "<stem>.locations.json side file), checks it and prints a summary.\n"
                       "Exit status: 0 success, 1 bad map or unwritable output, 2 bad command line.");
  cli.positional("MAPFILE", "the map to load", map_file, true);
  cli.flag("table", "Print the geodesic distance (m) between every pair of named points", table);
  cli.option("octree", "OUT.bt", "Write the static world as an OctoMap binary tree", octree);
  cli.option("export-ros", "PREFIX", "Write PREFIX.yaml, PREFIX.pgm and PREFIX.locations.json", export_ros);
  cli.option("render", "OUT.ppm",
             "Draw the map (walls dark, service locations red, docks green); OUT.pgm draws gray levels", render_file);
  cli.option("scale", "PX", "Pixels per cell side for --render, 1 to 64", scale);
  cli.parse_or_exit(argc, argv);
  const std::string render_ext = std::filesystem::path(render_file).extension().string();
  if (!render_file.empty() && render_ext != ".ppm" && render_ext != ".pgm") {
    cli.usage_error("--render writes .ppm or .pgm files, not '" + render_ext + "'");
  }
  if (scale < 1 || scale > 64) cli.usage_error("--scale needs a whole number of pixels from 1 to 64");

  try {
    const auto t0 = std::chrono::steady_clock::now();
    const hmr::Map map = hmr::Map::load(map_file);
    const double load_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    print_summary(map, map_file, load_ms);
    if (table) print_table(map.distances());
    if (!octree.empty()) {
      map.write_octree(octree);
      std::cout << "wrote octree " << octree << " (" << map.octree().getNumLeafNodes() << " leaves, "
                << map.octree().getResolution() << " m voxels)\n";
    }
    if (!export_ros.empty()) {
      map.write_ros(export_ros);
      std::cout << "wrote ROS map (yaml, pgm, locations.json) with prefix " << export_ros << "\n";
    }
    if (!render_file.empty()) {
      const auto px = static_cast<long long>(scale);
      if (static_cast<long long>(map.grid().width()) * map.grid().height() * px * px > 200'000'000LL)
        throw hmr::MapError(render_file + ": the image would be too large; lower --scale");
      render(map, render_file, static_cast<int>(scale));
      std::cout << "wrote image " << render_file << "\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "hmr_map: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
