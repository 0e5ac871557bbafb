#include "hmr/map.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <mutex>
#include <sstream>
#include <system_error>
#include <type_traits>
#include <unordered_map>
#include <utility>

#include <nlohmann/json.hpp>
#include <octomap/OcTree.h>
#include <yaml-cpp/yaml.h>

#include "hmr/jump_point_search.hpp"

namespace hmr {

struct Map::OctreeCache {
  std::once_flag once;
  std::unique_ptr<octomap::OcTree> tree;
};

namespace {

// ---------------------------------------------------------------------------------------------
// Small helpers

std::string cell_text(GridCell c) {
  // Appended piecewise: GCC 12 flags "literal" + std::string&& with a false -Wrestrict warning.
  std::string s = "(";
  s += std::to_string(c.col);
  s += ", ";
  s += std::to_string(c.row);
  s += ')';
  return s;
}

// Shortest text that reads back to the same double, always with a fraction or exponent so that
// YAML readers see a float ("1.0", "0.05", "-3.5").
std::string number_text(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, r.ptr);
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

bool valid_name(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
  });
}

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  return s.substr(first, s.find_last_not_of(" \t\r") - first + 1);
}

std::vector<std::string_view> split_words(std::string_view s) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    const std::size_t start = i;
    while (i < s.size() && s[i] != ' ' && s[i] != '\t') ++i;
    if (i > start) words.push_back(s.substr(start, i - start));
  }
  return words;
}

template <typename T>
std::optional<T> parse_number(std::string_view s) {
  T value{};
  const auto r = std::from_chars(s.data(), s.data() + s.size(), value);
  if (r.ec != std::errc{} || r.ptr != s.data() + s.size()) return std::nullopt;
  if constexpr (std::is_floating_point_v<T>) {
    if (!std::isfinite(value)) return std::nullopt;
  }
  return value;
}

std::string read_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw MapError(file.string() + ": cannot open the file");
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Index of the unordered pair i < j among n points in a packed upper triangle.
std::size_t pair_index(std::size_t i, std::size_t j, std::size_t n) { return i * n - i * (i + 1) / 2 + (j - i - 1); }

std::vector<Eigen::Vector2d> to_world(const OccupancyGrid& grid, const std::vector<GridCell>& cells,
                                      const Eigen::Vector2d& from, const Eigen::Vector2d& to) {
  // The end points lie in the first and last cells, and a cell is convex, so joining them to the
  // cell centres keeps the path collision-free.
  std::vector<Eigen::Vector2d> points{from};
  for (GridCell c : cells) {
    const Eigen::Vector2d p = grid.center_of(c);
    if (p != points.back()) points.push_back(p);
  }
  if (to != points.back()) points.push_back(to);
  return points;
}

// ---------------------------------------------------------------------------------------------
// Checks shared by every source of named points. `where(i)` prefixes the message about point i
// ("file:line" in the text format, the JSON file for ROS maps).

template <typename Where>
void check_locations(const OccupancyGrid& grid, const std::vector<NamedLocation>& locations, Where where) {
  std::unordered_map<std::string_view, std::size_t> by_name;
  std::unordered_map<std::size_t, std::size_t> by_cell;
  for (std::size_t i = 0; i < locations.size(); ++i) {
    const NamedLocation& l = locations[i];
    const auto fail = [&](const std::string& problem) { throw MapError(where(i) + ": " + problem); };
    if (!valid_name(l.name))
      fail("invalid location name '" + l.name + "' (use letters, digits, '_' and '-')");
    if (const auto [it, inserted] = by_name.emplace(l.name, i); !inserted) {
      const std::string first = where(it->second);
      fail("duplicate location name '" + l.name + "'" + (first != where(i) ? " (first at " + first + ")" : ""));
    }
    if (!grid.contains(l.cell))
      fail("location '" + l.name + "' at cell " + cell_text(l.cell) + " is outside the " +
           std::to_string(grid.width()) + "x" + std::to_string(grid.height()) + " grid");
    if (!grid.free(l.cell)) fail("location '" + l.name + "' at cell " + cell_text(l.cell) + " is inside a wall");
    if (!l.position.allFinite() || grid.cell_of(l.position) != l.cell)
      fail("position of location '" + l.name + "' is not inside its cell " + cell_text(l.cell));
    // Two points in one cell would be indistinguishable to the planner.
    if (const auto [it, inserted] = by_cell.emplace(grid.index(l.cell), i); !inserted)
      fail("location '" + l.name + "' shares cell " + cell_text(l.cell) + " with '" + locations[it->second].name +
           "'");
  }
}

// ---------------------------------------------------------------------------------------------
// Octree

std::unique_ptr<octomap::OcTree> build_octree(const OccupancyGrid& grid) {
  const double res = grid.resolution();
  auto tree = std::make_unique<octomap::OcTree>(res);
  const int levels = std::max(1, static_cast<int>(std::lround(2.0 / res)));  // walls about 2 m high
  const float occupied = tree->getClampingThresMaxLog();
  const float free = tree->getClampingThresMinLog();
  std::size_t since_prune = 0;
  for (int row = 0; row < grid.height(); ++row) {
    for (int col = 0; col < grid.width(); ++col) {
      const Eigen::Vector2d c = grid.center_of({col, row});
      const float value = grid.free({col, row}) ? free : occupied;
      for (int k = 0; k < levels; ++k) {
        tree->setNodeValue(octomap::point3d(static_cast<float>(c.x()), static_cast<float>(c.y()),
                                            static_cast<float>((k + 0.5) * res)),
                           value, /*lazy_eval=*/true);
      }
      since_prune += static_cast<std::size_t>(levels);
    }
    // Big fine-resolution maps would otherwise hold every voxel in memory before the final prune.
    if (since_prune > (1u << 21)) {
      tree->prune();
      since_prune = 0;
    }
  }
  tree->updateInnerOccupancy();
  tree->prune();
  return tree;
}

// ---------------------------------------------------------------------------------------------
// ROS map_server maps

struct Pgm {
  int width = 0;
  int height = 0;
  std::vector<double> gray;  // 0 (black) .. 255 (white), first row is the top of the image
};

Pgm read_pgm(const std::filesystem::path& file) {
  const std::string data = read_file(file);
  const auto fail = [&](const std::string& problem) -> Pgm { throw MapError(file.string() + ": " + problem); };
  if (data.size() < 2 || data[0] != 'P' || (data[1] != '5' && data[1] != '2'))
    return fail("not a PGM image (only binary P5 and plain P2 grayscale PGM are supported)");
  const bool binary = data[1] == '5';
  std::size_t pos = 2;
  // Header: width, height, maxval, separated by whitespace and '#' comments.
  const auto next_token = [&]() -> std::optional<long long> {
    for (;;) {
      while (pos < data.size() && std::isspace(static_cast<unsigned char>(data[pos]))) ++pos;
      if (pos < data.size() && data[pos] == '#') {
        while (pos < data.size() && data[pos] != '\n') ++pos;
        continue;
      }
      break;
    }
    const std::size_t start = pos;
    while (pos < data.size() && std::isdigit(static_cast<unsigned char>(data[pos]))) ++pos;
    if (pos == start) return std::nullopt;
    return parse_number<long long>(std::string_view(data).substr(start, pos - start));
  };
  const auto w = next_token();
  const auto h = next_token();
  const auto maxval = next_token();
  if (!w || !h || !maxval) return fail("malformed PGM header");
  if (*w <= 0 || *h <= 0 || *w > 1'000'000 || *h > 1'000'000 || *w * *h > 400'000'000)
    return fail("unsupported image size " + std::to_string(*w) + "x" + std::to_string(*h));
  if (*maxval < 1 || *maxval > 255) return fail("only 8-bit PGM images are supported (maxval 1..255)");
  Pgm pgm{static_cast<int>(*w), static_cast<int>(*h), {}};
  const std::size_t n = static_cast<std::size_t>(*w * *h);
  // Every pixel takes a byte at least: a short file declaring a huge image is refused before
  // anything is allocated for it (a 60-byte P2 file asked for 3.2 GB).
  if (data.size() < pos || data.size() - pos < n) return fail("image data is truncated");
  pgm.gray.reserve(n);
  const double scale = 255.0 / static_cast<double>(*maxval);
  if (binary) {
    ++pos;  // exactly one whitespace byte ends the header
    if (data.size() < pos + n) return fail("image data is truncated");
    for (std::size_t i = 0; i < n; ++i) {
      const auto v = static_cast<unsigned char>(data[pos + i]);
      if (v > *maxval) return fail("pixel value " + std::to_string(v) + " exceeds maxval");
      pgm.gray.push_back(v * scale);
    }
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      const auto v = next_token();
      if (!v) return fail("image data is truncated or not a number");
      if (*v > *maxval) return fail("pixel value " + std::to_string(*v) + " exceeds maxval");
      pgm.gray.push_back(static_cast<double>(*v) * scale);
    }
  }
  return pgm;
}

// What a map_server YAML file says, checked.
struct RosMapYaml {
  std::string image;
  Eigen::Vector2d origin;
  double resolution = 0.0, occupied_thresh = 0.0, free_thresh = 0.0;
  bool negate = false;
  std::string locations_file;  // our side file of named points
};

RosMapYaml read_ros_yaml(const std::filesystem::path& yaml_file) {
  const std::string yaml_name = yaml_file.string();
  const auto fail = [&](const std::string& problem) -> RosMapYaml { throw MapError(yaml_name + ": " + problem); };
  YAML::Node doc;
  try {
    doc = YAML::LoadFile(yaml_name);
  } catch (const YAML::BadFile&) {
    return fail("cannot open the file");
  } catch (const YAML::Exception& e) {
    return fail(std::string("invalid YAML: ") + e.what());
  }
  if (!doc.IsMap()) return fail("expected a ROS map_server YAML mapping");

  RosMapYaml y;
  std::vector<double> origin;
  y.locations_file = yaml_file.stem().string() + ".locations.json";
  try {
    for (const char* key : {"image", "resolution", "origin", "occupied_thresh", "free_thresh"})
      if (!doc[key]) return fail(std::string("missing key '") + key + "'");
    y.image = doc["image"].as<std::string>();
    y.resolution = doc["resolution"].as<double>();
    origin = doc["origin"].as<std::vector<double>>();
    y.occupied_thresh = doc["occupied_thresh"].as<double>();
    y.free_thresh = doc["free_thresh"].as<double>();
    if (const YAML::Node n = doc["negate"]) {
      int as_int = 0;
      y.negate = YAML::convert<int>::decode(n, as_int) ? as_int != 0 : n.as<bool>();
    }
    if (const YAML::Node m = doc["mode"]) {
      const std::string mode = m.as<std::string>();
      // "scale" differs from "trinary" only in the cost of unknown cells, which count as walls here.
      if (mode != "trinary" && mode != "scale")
        return fail("unsupported mode '" + mode + "' (trinary or scale)");
    }
    if (const YAML::Node l = doc["hmr_locations"]) y.locations_file = l.as<std::string>();
  } catch (const YAML::Exception& e) {
    return fail(std::string("bad value: ") + e.what());
  }
  if (!std::isfinite(y.resolution) || y.resolution <= 0.0) return fail("resolution must be positive");
  if (origin.size() != 3 || !std::all_of(origin.begin(), origin.end(), [](double v) { return std::isfinite(v); }))
    return fail("origin must be [x, y, yaw]");
  if (origin[2] != 0.0) return fail("rotated maps (origin yaw != 0) are not supported");
  if (!(y.free_thresh >= 0.0 && y.free_thresh <= y.occupied_thresh && y.occupied_thresh <= 1.0))
    return fail("thresholds must satisfy 0 <= free_thresh <= occupied_thresh <= 1");
  y.origin = Eigen::Vector2d(origin[0], origin[1]);
  return y;
}

OccupancyGrid ros_grid(const Pgm& pgm, const RosMapYaml& yaml) {
  OccupancyGrid grid(pgm.width, pgm.height, yaml.resolution, yaml.origin);
  for (int r = 0; r < pgm.height; ++r) {
    for (int c = 0; c < pgm.width; ++c) {
      const double gray = pgm.gray[static_cast<std::size_t>(r) * static_cast<std::size_t>(pgm.width) +
                                   static_cast<std::size_t>(c)];
      const double occupancy = yaml.negate ? gray / 255.0 : (255.0 - gray) / 255.0;
      // map_server calls a pixel free below free_thresh, occupied above occupied_thresh and unknown
      // in between; a robot must not drive into the unknown, so only free pixels are free.
      grid.set_free({c, pgm.height - 1 - r}, occupancy < yaml.free_thresh);  // image row 0 is the top
    }
  }
  return grid;
}

// The side file's named points ({"locations": [{"name", "kind", "x", "y"}, ...]}), in the
// cells of `grid`; check_locations checks them.
std::vector<NamedLocation> read_ros_locations(const std::filesystem::path& json_path, const OccupancyGrid& grid) {
  const std::string json_name = json_path.string();
  const auto fail = [&](const std::string& problem) -> std::vector<NamedLocation> {
    throw MapError(json_name + ": " + problem);
  };
  std::vector<NamedLocation> locations;
  try {
    const nlohmann::json doc = nlohmann::json::parse(read_file(json_path));
    if (!doc.is_object() || !doc.contains("locations") || !doc["locations"].is_array())
      return fail("expected {\"locations\": [...]}");
    for (const nlohmann::json& entry : doc["locations"]) {
      const std::string at = "location " + std::to_string(locations.size() + 1);
      if (!entry.is_object()) return fail(at + ": expected an object");
      for (const char* key : {"name", "x", "y", "kind"})
        if (!entry.contains(key)) return fail(at + ": missing '" + key + "'");
      if (!entry["name"].is_string() || !entry["kind"].is_string() || !entry["x"].is_number() ||
          !entry["y"].is_number())
        return fail(at + ": 'name' and 'kind' must be strings, 'x' and 'y' numbers");
      const std::string kind = entry["kind"].get<std::string>();
      if (kind != "service" && kind != "dock")
        return fail(at + ": kind must be \"service\" or \"dock\", not \"" + kind + "\"");
      NamedLocation l;
      l.name = entry["name"].get<std::string>();
      l.kind = kind == "dock" ? LocationKind::dock : LocationKind::service;
      l.position = Eigen::Vector2d(entry["x"].get<double>(), entry["y"].get<double>());
      l.cell = grid.cell_of(l.position);
      locations.push_back(std::move(l));
    }
  } catch (const nlohmann::json::exception& e) {
    return fail(std::string("invalid JSON: ") + e.what());
  }
  return locations;
}

Map load_ros_checked(const std::filesystem::path& yaml_file);

// Whatever goes wrong reading outside files is the input's fault: said as a MapError, never an
// exception of another kind that a caller does not expect (fuzz.short_runs once ended with one).
Map load_ros(const std::filesystem::path& yaml_file) {
  try {
    return load_ros_checked(yaml_file);
  } catch (const MapError&) {
    throw;
  } catch (const std::exception& e) {
    throw MapError(yaml_file.string() + ": " + e.what());
  }
}

Map load_ros_checked(const std::filesystem::path& yaml_file) {
  const RosMapYaml yaml = read_ros_yaml(yaml_file);
  const std::filesystem::path dir = yaml_file.parent_path();
  OccupancyGrid grid = ros_grid(read_pgm(dir / yaml.image), yaml);  // an absolute path replaces dir
  const std::filesystem::path json_path = dir / yaml.locations_file;
  std::vector<NamedLocation> locations = read_ros_locations(json_path, grid);
  check_locations(grid, locations, [&](std::size_t) { return json_path.string(); });
  return Map::from_grid(yaml_file.stem().string(), std::move(grid), std::move(locations), yaml_file.string());
}

// ---------------------------------------------------------------------------------------------
// Our text format (docs/map.md)

// Reads the format line by line: statements until 'grid', then its rows and 'end', then more
// statements. Every problem is a MapError "source:line: ...", or "source: ..." for what is
// missing at the end. One reader reads one text.
class TextMapReader {
 public:
  explicit TextMapReader(std::string_view source_name) : source_(source_name) {}

  Map read(std::string_view text) {
    std::size_t pos = 0;
    while (pos < text.size()) {
      const std::size_t eol = std::min(text.find('\n', pos), text.size());
      const std::string_view raw = text.substr(pos, eol - pos);
      pos = eol + 1;
      ++line_no_;
      if (in_grid_) grid_line(trim(raw));
      else statement_line(raw);
    }
    return finish();
  }

 private:
  [[noreturn]] void fail(const std::string& problem) const {
    throw MapError(source_ + ":" + std::to_string(line_no_) + ": " + problem);
  }
  [[noreturn]] void fail_file(const std::string& problem) const { throw MapError(source_ + ": " + problem); }

  void grid_line(std::string_view row) {
    if (static_cast<int>(rows_.size()) == height_) {
      if (row != "end") fail("expected 'end' after the " + std::to_string(height_) + " grid rows");
      in_grid_ = false;
      return;
    }
    if (row == "end")
      fail("grid ended after " + std::to_string(rows_.size()) + " rows, expected " + std::to_string(height_));
    if (static_cast<int>(row.size()) != width_)
      fail("grid row " + std::to_string(rows_.size() + 1) + " has " + std::to_string(row.size()) +
           " cells, expected " + std::to_string(width_));
    if (const auto bad = row.find_first_not_of("#."); bad != std::string_view::npos)
      fail("grid row " + std::to_string(rows_.size() + 1) + ": unexpected character '" + std::string(1, row[bad]) +
           "' at column " + std::to_string(bad) + " ('#' is a wall, '.' free floor)");
    rows_.push_back(row);
  }

  void statement_line(std::string_view raw) {
    const std::string_view line = trim(raw.substr(0, raw.find('#')));
    if (line.empty()) return;
    const std::vector<std::string_view> words = split_words(line);
    const std::string_view keyword = words[0];
    const auto expect_args = [&](std::size_t n, const char* usage) {
      if (words.size() != n + 1) fail("'" + std::string(keyword) + "' expects " + usage);
    };

    if (!header_seen_) {
      if (keyword != "hmr-map") fail("expected the header 'hmr-map 1'");
      expect_args(1, "the format version (hmr-map 1)");
      if (words[1] != "1") fail("unsupported format version '" + std::string(words[1]) + "' (this reader knows 1)");
      header_seen_ = true;
    } else if (keyword == "name") {
      expect_args(1, "a name");
      if (name_) fail("duplicate 'name'");
      if (!valid_name(words[1])) fail("invalid map name '" + std::string(words[1]) + "'");
      name_ = std::string(words[1]);
    } else if (keyword == "resolution") {
      expect_args(1, "metres per cell");
      if (resolution_) fail("duplicate 'resolution'");
      resolution_ = parse_number<double>(words[1]);
      if (!resolution_ || *resolution_ <= 0.0) fail("resolution must be a positive number of metres per cell");
    } else if (keyword == "origin") {
      expect_args(2, "the world x y of the lower-left corner");
      if (origin_) fail("duplicate 'origin'");
      const auto x = parse_number<double>(words[1]);
      const auto y = parse_number<double>(words[2]);
      if (!x || !y) fail("origin must be two numbers");
      origin_ = Eigen::Vector2d(*x, *y);
    } else if (keyword == "grid") {
      expect_args(2, "width and height in cells");
      grid_statement(words[1], words[2]);
    } else if (keyword == "location" || keyword == "dock") {
      expect_args(3, "a name, a column and a row (row 0 is the bottom row)");
      location_statement(keyword == "dock" ? LocationKind::dock : LocationKind::service, words[1], words[2], words[3]);
    } else if (keyword == "end") {
      fail("'end' without a grid");
    } else {
      fail("unknown keyword '" + std::string(keyword) + "'");
    }
  }

  void grid_statement(std::string_view width, std::string_view height) {
    if (grid_seen_) fail("duplicate 'grid'");
    const auto w = parse_number<int>(width);
    const auto h = parse_number<int>(height);
    if (!w || !h || *w <= 0 || *h <= 0 || *w > 100'000 || *h > 100'000)
      fail("grid size must be two positive whole numbers");
    width_ = *w;
    height_ = *h;
    grid_seen_ = in_grid_ = true;
  }

  void location_statement(LocationKind kind, std::string_view name, std::string_view col, std::string_view row) {
    const auto c = parse_number<int>(col);
    const auto r = parse_number<int>(row);
    if (!c || !r) fail("column and row must be whole numbers");
    NamedLocation l;
    l.name = std::string(name);
    l.kind = kind;
    l.cell = {*c, *r};
    locations_.push_back(std::move(l));
    location_lines_.push_back(line_no_);
  }

  Map finish() {
    if (in_grid_)
      fail("file ended inside the grid (" + std::to_string(rows_.size()) + " of " + std::to_string(height_) +
           " rows, then 'end')");
    if (!header_seen_) fail_file("empty map: expected the header 'hmr-map 1'");
    if (!resolution_) fail_file("missing 'resolution'");
    if (!origin_) fail_file("missing 'origin'");
    if (!grid_seen_) fail_file("missing 'grid'");

    OccupancyGrid grid(width_, height_, *resolution_, *origin_);
    for (int t = 0; t < height_; ++t)
      for (int col = 0; col < width_; ++col)
        grid.set_free({col, height_ - 1 - t},
                      rows_[static_cast<std::size_t>(t)][static_cast<std::size_t>(col)] == '.');
    for (NamedLocation& l : locations_)
      if (grid.contains(l.cell)) l.position = grid.center_of(l.cell);
      else l.position = Eigen::Vector2d::Constant(std::nan(""));
    check_locations(grid, locations_,
                    [&](std::size_t i) { return source_ + ":" + std::to_string(location_lines_[i]); });

    std::string map_name = name_ ? *name_ : std::filesystem::path(source_).stem().string();
    if (map_name.empty()) map_name = "map";
    return Map::from_grid(std::move(map_name), std::move(grid), std::move(locations_), source_);
  }

  const std::string source_;
  std::size_t line_no_ = 0;
  bool header_seen_ = false;
  std::optional<std::string> name_;
  std::optional<double> resolution_;
  std::optional<Eigen::Vector2d> origin_;
  int width_ = 0, height_ = 0;
  bool grid_seen_ = false, in_grid_ = false;
  std::vector<std::string_view> rows_;  // top row first, as written; views into the text
  std::vector<NamedLocation> locations_;
  std::vector<std::size_t> location_lines_;
};

}  // namespace

// -----------------------------------------------------------------------------------------------

Map Map::load(const std::filesystem::path& file) {
  const std::string ext = file.extension().string();
  if (ext == ".yaml" || ext == ".yml") return load_ros(file);
  if (ext == ".map") return from_text(read_file(file), file.string());
  throw MapError(file.string() + ": unknown map format '" + ext + "' (expected .map or .yaml)");
}

Map Map::from_text(std::string_view text, std::string_view source_name) {
  return TextMapReader(source_name).read(text);
}

Map Map::from_grid(std::string name, OccupancyGrid grid, std::vector<NamedLocation> locations,
                   std::string_view source_name) {
  const std::string source(source_name);
  const auto fail = [&](const std::string& problem) -> Map { throw MapError(source + ": " + problem); };
  check_locations(grid, locations, [&](std::size_t) { return source; });
  const std::size_t n = locations.size();
  if (n >= kNoLocation) return fail("too many named locations");
  if (std::none_of(locations.begin(), locations.end(),
                   [](const NamedLocation& l) { return l.kind == LocationKind::dock; }))
    return fail("the map has no dock");

  Map map;
  map.name_ = std::move(name);
  map.grid_ = std::move(grid);
  map.locations_ = std::move(locations);
  map.octree_ = std::make_shared<OctreeCache>();

  // One search per unordered pair; the reverse path is the same path backwards.
  std::vector<double> meters(n * n, 0.0);
  map.paths_.resize(n * (n - 1) / 2);
  JumpPointSearch search(map.grid_);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      std::optional<GridPath> p = search.find(map.locations_[i].cell, map.locations_[j].cell);
      if (!p)
        return fail("location '" + map.locations_[j].name + "' is not reachable from '" + map.locations_[i].name + "'");
      meters[i * n + j] = meters[j * n + i] = p->cost_cells * map.grid_.resolution();
      map.paths_[pair_index(i, j, n)] = std::move(p->waypoints);
    }
  }
  std::vector<std::string> names;
  std::vector<bool> is_dock;
  for (const NamedLocation& l : map.locations_) {
    names.push_back(l.name);
    is_dock.push_back(l.kind == LocationKind::dock);
  }
  map.distances_ = DistanceTable(std::move(names), std::move(is_dock), std::move(meters));
  return map;
}

std::vector<Eigen::Vector2d> Map::path(LocationId from, LocationId to) const {
  const NamedLocation& a = locations_.at(from);
  const NamedLocation& b = locations_.at(to);
  if (from == to) return {a.position};
  const std::size_t n = locations_.size();
  const std::size_t i = std::min(from, to);
  const std::size_t j = std::max(from, to);
  std::vector<GridCell> cells = paths_[pair_index(i, j, n)];
  if (from > to) std::reverse(cells.begin(), cells.end());
  return to_world(grid_, cells, a.position, b.position);
}

std::optional<std::vector<Eigen::Vector2d>> Map::plan(const Eigen::Vector2d& from, const Eigen::Vector2d& to) const {
  const std::optional<GridPath> p = jump_point_search(grid_, grid_.cell_of(from), grid_.cell_of(to));
  if (!p) return std::nullopt;
  return to_world(grid_, p->waypoints, from, to);
}

std::optional<Map::Nearest> Map::nearest_along_floor(const Eigen::Vector2d& point) const {
  // Nearest in a straight line first: once a point's straight line is longer than the best
  // way found, no way to it can be shorter.
  std::vector<std::pair<double, LocationId>> by_line;
  for (LocationId id = 0; id < locations_.size(); ++id)
    by_line.emplace_back((locations_[id].position - point).norm(), id);
  std::sort(by_line.begin(), by_line.end());
  LocationId best = kNoLocation;
  double best_m = std::numeric_limits<double>::infinity();
  for (const auto& [line_m, id] : by_line) {
    if (line_m >= best_m) break;
    const auto way = plan(point, locations_[id].position);
    if (!way) continue;
    double meters = 0;
    for (std::size_t k = 1; k < way->size(); ++k) meters += ((*way)[k] - (*way)[k - 1]).norm();
    if (meters < best_m) best_m = meters, best = id;
  }
  if (best == kNoLocation) return std::nullopt;
  return Nearest{best, best_m};
}

const octomap::OcTree& Map::octree() const {
  std::call_once(octree_->once, [this] { octree_->tree = build_octree(grid_); });
  return *octree_->tree;
}

void Map::write_octree(const std::filesystem::path& file) const {
  // The const writer: octree() is already pruned and at maximum likelihood.
  if (!octree().writeBinaryConst(file.string())) throw MapError(file.string() + ": cannot write the octree");
}

void Map::write_ros(const std::filesystem::path& prefix) const {
  std::filesystem::path base = prefix;
  if (base.extension() == ".yaml") base.replace_extension();
  const std::string stem = base.filename().string();
  if (stem.empty()) throw MapError(prefix.string() + ": the export prefix needs a file name");
  const std::filesystem::path dir = base.parent_path();
  if (!dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw MapError(dir.string() + ": cannot create the folder: " + ec.message());
  }
  const auto write = [](const std::filesystem::path& file, const std::string& content) {
    std::ofstream out(file, std::ios::binary);
    out << content;
    if (!out.flush()) throw MapError(file.string() + ": cannot write the file");
  };

  // map_saver's conventions: 254 free, 0 occupied, first image row at the top.
  std::string pgm = "P5\n# hmr-fleet map " + name_ + "\n" + std::to_string(grid_.width()) + " " +
                    std::to_string(grid_.height()) + "\n255\n";
  for (int row = grid_.height() - 1; row >= 0; --row)
    for (int col = 0; col < grid_.width(); ++col) pgm.push_back(static_cast<char>(grid_.free({col, row}) ? 254 : 0));
  write(dir / (stem + ".pgm"), pgm);

  // One point per line keeps the file diffable.
  std::string json = "{\"locations\": [\n";
  for (std::size_t i = 0; i < locations_.size(); ++i) {
    const NamedLocation& l = locations_[i];
    const nlohmann::ordered_json point{{"name", l.name},
                                       {"kind", l.kind == LocationKind::dock ? "dock" : "service"},
                                       {"x", l.position.x()},
                                       {"y", l.position.y()}};
    json += "  " + point.dump() + (i + 1 < locations_.size() ? ",\n" : "\n");
  }
  json += "]}\n";
  write(dir / (stem + ".locations.json"), json);

  std::ostringstream yaml;
  yaml << "# ROS map_server map exported from hmr-fleet map '" << name_ << "'.\n"
       << "# Named points (service locations and docks, world metres) are in hmr_locations.\n"
       << "image: " << stem << ".pgm\n"
       << "mode: trinary\n"
       << "resolution: " << number_text(grid_.resolution()) << "\n"
       << "origin: [" << number_text(grid_.origin().x()) << ", " << number_text(grid_.origin().y()) << ", 0.0]\n"
       << "negate: 0\n"
       << "occupied_thresh: 0.65\n"
       << "free_thresh: 0.196\n"
       << "hmr_locations: " << stem << ".locations.json\n";
  write(dir / (stem + ".yaml"), yaml.str());
}

}  // namespace hmr
