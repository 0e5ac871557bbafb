#include "hmr/world/snapshot.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace hmr::world {
namespace {

constexpr int kFormat = 1;

double finite(const nlohmann::json& body, const char* field) {
  const double v = body.at(field).get<double>();
  if (!std::isfinite(v)) throw std::runtime_error(std::string("'") + field + "' is not a finite number");
  return v;
}

}  // namespace

WorldSnapshot snapshot(const World& world) {
  WorldSnapshot s;
  s.time = world.time();
  for (const RobotState& r : world.states()) s.bodies.push_back({r.id, r.pose, r.energy_j, r.load_kg});
  return s;
}

std::string to_json(const WorldSnapshot& s) {
  nlohmann::json bodies = nlohmann::json::array();
  for (const auto& b : s.bodies)
    bodies.push_back({{"robot", b.robot.str()}, {"x", b.pose.position.x()}, {"y", b.pose.position.y()},
                      {"yaw", b.pose.yaw}, {"energy_j", b.energy_j}, {"load_kg", b.load_kg}});
  return nlohmann::json{{"format", kFormat}, {"time_ms", s.time}, {"bodies", bodies}}.dump();
}

WorldSnapshot snapshot_from_json(const std::string& text) {
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    if (j.at("format").get<int>() != kFormat)
      throw std::runtime_error("format " + j.at("format").dump() + ", not " + std::to_string(kFormat));
    WorldSnapshot s;
    s.time = j.at("time_ms").get<Millis>();
    if (s.time < 0) throw std::runtime_error("'time_ms' is negative");
    for (const auto& b : j.at("bodies")) {
      const auto id = RobotId::parse(b.at("robot").get<std::string>());
      if (!id) throw std::runtime_error("'" + b.at("robot").get<std::string>() + "' is not a robot id");
      s.bodies.push_back({*id, {{finite(b, "x"), finite(b, "y")}, finite(b, "yaw")}, finite(b, "energy_j"),
                          finite(b, "load_kg")});
    }
    return s;
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(e.what());
  }
}

void restore(World& world, const Fleet& fleet, const WorldSnapshot& s, std::uint64_t robots_per_class) {
  world.resume_at(s.time);
  for (const RobotId& id : fleet.robots()) {
    if (robots_per_class > 0 && static_cast<std::uint64_t>(id.index) >= robots_per_class) continue;
    const RobotClass& cls = fleet.robot_class(id.cls);
    const auto saved = std::find_if(s.bodies.begin(), s.bodies.end(), [&](const auto& b) { return b.robot == id; });
    if (saved == s.bodies.end()) {
      add_on_start_dock(world, id, cls);
      continue;
    }
    const double energy = std::clamp(saved->energy_j, 0.0, cls.initial_energy_j);
    try {
      world.add_robot(id, cls, saved->pose, energy);
    } catch (const std::invalid_argument&) {  // another body took its place first: beside it
      const auto place = world.start_positions(saved->pose.position, 1);
      if (place.empty()) throw std::runtime_error("no room left near where " + id.str() + " stood");
      world.add_robot(id, cls, {place.front(), saved->pose.yaw}, energy);
    }
    world.set_load(id, saved->load_kg);
  }
}

std::optional<WorldSnapshot> read_snapshot(const std::string& path) {
  if (!std::filesystem::exists(path)) return std::nullopt;
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  if (!in) throw std::runtime_error("cannot read the world state " + path);
  try {
    return snapshot_from_json(text.str());
  } catch (const std::exception& e) {
    throw std::runtime_error("the world state " + path + " is not one: " + e.what());
  }
}

void write_snapshot(const std::string& path, const WorldSnapshot& s) {
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary, std::ios::trunc);
    out << to_json(s) << "\n";
    if (!out.flush()) throw std::runtime_error("cannot write the world state " + temporary);
  }
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  if (error) throw std::runtime_error("cannot write the world state " + path + ": " + error.message());
}

}  // namespace hmr::world
