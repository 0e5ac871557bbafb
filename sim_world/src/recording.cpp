#include "hmr/world/recording.hpp"

#include <istream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace hmr::world {
namespace {

constexpr int kFormat = 1;

CommandKind kind_from(const std::string& s) {
  if (s == "hold") return CommandKind::hold;
  if (s == "follow") return CommandKind::follow;
  if (s == "charge") return CommandKind::charge;
  throw std::invalid_argument("unknown command kind '" + s + "'");
}

}  // namespace

const char* to_string(CommandKind k) {
  switch (k) {
    case CommandKind::hold: return "hold";
    case CommandKind::follow: return "follow";
    case CommandKind::charge: return "charge";
  }
  return "hold";
}

void apply(World& world, const RecordedCommand& c) {
  world.set_load(c.robot, c.load_kg);
  switch (c.kind) {
    case CommandKind::hold: world.hold(c.robot, c.command_id, c.path.empty()); break;
    case CommandKind::follow: world.follow(c.robot, c.path, c.max_speed_mps, c.command_id, c.urgent); break;
    case CommandKind::charge: world.charge(c.robot, c.path, c.command_id, c.charge_ms); break;
  }
}

std::string to_json_line(const RecordingHeader& h) {
  return nlohmann::json{{"world_recording", kFormat}, {"fleet", h.fleet_file}, {"map", h.map_file},
                        {"step_ms", h.step_ms}, {"robots_per_class", h.robots_per_class},
                        {"overtaking", h.overtaking}}
      .dump();
}

std::string to_json_line(const RecordedCommand& c) {
  nlohmann::json path = nlohmann::json::array();
  for (const auto& p : c.path) path.push_back({p.x(), p.y()});
  nlohmann::json j{{"t_ms", c.time}, {"robot", c.robot.str()}, {"kind", to_string(c.kind)}, {"id", c.command_id},
                   {"path", path}, {"max_speed_mps", c.max_speed_mps}, {"load_kg", c.load_kg}};
  if (c.charge_ms) j["charge_ms"] = *c.charge_ms;
  if (c.urgent) j["urgent"] = true;
  return j.dump();
}

Recording read_recording(std::istream& in) {
  Recording rec;
  std::string line;
  std::size_t number = 0;
  bool have_header = false;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty()) continue;
    try {
      const auto j = nlohmann::json::parse(line);
      if (!have_header) {
        if (j.value("world_recording", 0) != kFormat) throw std::invalid_argument("not a world recording header");
        rec.header = {j.at("fleet").get<std::string>(), j.at("map").get<std::string>(), j.at("step_ms").get<Millis>(),
                      j.at("robots_per_class").get<std::uint64_t>(), j.value("overtaking", false)};
        have_header = true;
        continue;
      }
      RecordedCommand c;
      c.time = j.at("t_ms").get<Millis>();
      const auto id = RobotId::parse(j.at("robot").get<std::string>());
      if (!id) throw std::invalid_argument("bad robot id");
      c.robot = *id;
      c.kind = kind_from(j.at("kind").get<std::string>());
      c.command_id = j.at("id").get<std::uint64_t>();
      for (const auto& p : j.at("path")) c.path.emplace_back(p.at(0).get<double>(), p.at(1).get<double>());
      c.max_speed_mps = j.at("max_speed_mps").get<double>();
      c.load_kg = j.at("load_kg").get<double>();
      if (j.contains("charge_ms")) c.charge_ms = j.at("charge_ms").get<Millis>();
      c.urgent = j.value("urgent", false);
      rec.commands.push_back(std::move(c));
    } catch (const std::exception& e) {
      throw std::runtime_error("world recording line " + std::to_string(number) + ": " + e.what());
    }
  }
  if (!have_header) throw std::runtime_error("world recording: no header line");
  return rec;
}

}  // namespace hmr::world
