#include "hmr/fleet.hpp"

#include <bit>
#include <charconv>
#include <cmath>
#include <set>

#include <nlohmann/json.hpp>

#include "hmr/validation.hpp"

namespace hmr {

using nlohmann::json;

int RobotClass::type_count() const { return std::popcount(type_mask); }

std::string RobotId::str() const { return "R" + std::to_string(cls) + "_" + std::to_string(index); }

std::optional<RobotId> RobotId::parse(std::string_view text) {
  if (text.size() < 4 || text.front() != 'R') return std::nullopt;
  const auto underscore = text.find('_');
  if (underscore == std::string_view::npos) return std::nullopt;
  RobotId id;
  const char* first = text.data() + 1;
  const char* mid = text.data() + underscore;
  const char* last = text.data() + text.size();
  auto [p1, e1] = std::from_chars(first, mid, id.cls);
  if (e1 != std::errc{} || p1 != mid || first == mid) return std::nullopt;
  auto [p2, e2] = std::from_chars(mid + 1, last, id.index);
  if (e2 != std::errc{} || p2 != last || mid + 1 == last) return std::nullopt;
  if (id.cls < 0 || id.index < 0) return std::nullopt;
  return id;
}

namespace {

// Collects field errors while reading a JSON document, so one load reports all of them.
class Reader {
 public:
  std::vector<FieldError> errors;

  const json* member(const json& obj, const std::string& path, const char* key, bool required = true) {
    if (obj.is_object()) {
      if (auto it = obj.find(key); it != obj.end()) return &*it;
    }
    if (required) errors.push_back({path + key, "is required"});
    return nullptr;
  }
  std::optional<double> positive(const json& obj, const std::string& path, const char* key) {
    const json* v = member(obj, path, key);
    if (!v) return std::nullopt;
    if (!v->is_number() || !std::isfinite(v->get<double>()) || v->get<double>() <= 0) {
      errors.push_back({path + key, "must be a positive number"});
      return std::nullopt;
    }
    return v->get<double>();
  }
  std::optional<std::string> text(const json& obj, const std::string& path, const char* key, bool required = true) {
    const json* v = member(obj, path, key, required);
    if (!v) return std::nullopt;
    if (!v->is_string() || v->get<std::string>().empty()) {
      errors.push_back({path + key, "must be a non-empty string"});
      return std::nullopt;
    }
    return v->get<std::string>();
  }
};

// A class's cold-start travel model: the expected leg time (fixed part, pace) and its bound,
// which must not promise less than the expected time.
TravelModel read_travel(Reader& r, const json& t, const std::string& path) {
  TravelModel m;
  const auto read = [&](const char* key, double& into, bool is_pace, bool required = true) {
    const json* v = r.member(t, path, key, required);
    if (!v) return;
    const double x = v->is_number() ? v->get<double>() : -1.0;
    if (is_pace ? !(x > 0.0 && x <= 1.0) : !(x >= 0.0 && x <= 600.0))
      r.errors.push_back({path + key, is_pace ? "must be a number in (0, 1]" : "must be a number of seconds in [0, 600]"});
    else
      into = x;
  };
  read("fixed_s", m.expected.fixed_s, false);
  read("pace", m.expected.pace, true);
  read("bound_fixed_s", m.bound.fixed_s, false);
  read("bound_pace", m.bound.pace, true);
  read("dock_exit_s", m.expected.dock_exit_s, false, false);
  read("bound_dock_exit_s", m.bound.dock_exit_s, false, false);
  if (m.valid() && (m.bound.fixed_s < m.expected.fixed_s || m.bound.pace > m.expected.pace ||
                    m.bound.dock_exit_s < m.expected.dock_exit_s))
    r.errors.push_back({path + "bound_pace", "the bound must be no faster than the expected time "
                                             "(bound_fixed_s >= fixed_s, bound_pace <= pace, "
                                             "bound_dock_exit_s >= dock_exit_s)"});
  return m;
}

// One class of the fleet file; `fleet` has its request types already.
RobotClass read_class(Reader& r, const json& c, const std::string& path, const Fleet& fleet) {
  RobotClass rc;
  rc.name = r.text(c, path, "name").value_or("");
  rc.start_dock = r.text(c, path, "start_dock").value_or("");
  rc.speed_mps = r.positive(c, path, "speed_mps").value_or(0);
  rc.capacity_kg = r.positive(c, path, "capacity_kg").value_or(0);
  rc.initial_energy_j = r.positive(c, path, "initial_energy_j").value_or(0);
  rc.weight_kg = r.positive(c, path, "weight_kg").value_or(0);
  if (r.member(c, path, "planning_speed_factor", false))
    r.errors.push_back({path + "planning_speed_factor",
                        "is replaced by \"travel\": {\"fixed_s\", \"pace\", \"bound_fixed_s\", \"bound_pace\"} "
                        "(docs/model.md, \"Travel times\")"});
  if (const json* t = r.member(c, path, "travel", false)) rc.travel = read_travel(r, *t, path + "travel.");
  if (const json* f = r.member(c, path, "energy_factor", false)) {
    if (!f->is_number() || !(f->get<double>() >= 1.0 && f->get<double>() <= 3.0))
      r.errors.push_back({path + "energy_factor", "must be a number from 1 to 3"});
    else
      rc.energy_factor = f->get<double>();
  }
  if (const json* n = r.member(c, path, "robots")) {
    if (!n->is_number_integer() || n->get<long long>() < 1 || n->get<long long>() > 10000)
      r.errors.push_back({path + "robots", "must be an integer from 1 to 10000"});
    else
      rc.robot_count = n->get<int>();
  }
  if (const json* served = r.member(c, path, "types")) {
    if (!served->is_array() || served->empty()) {
      r.errors.push_back({path + "types", "must be a non-empty array of request type names"});
    } else {
      for (std::size_t k = 0; k < served->size(); ++k) {
        const json& t = (*served)[k];
        const auto type = t.is_string() ? fleet.find_type(t.get<std::string>()) : std::nullopt;
        if (!type)
          r.errors.push_back({path + "types[" + std::to_string(k) + "]", "is not one of request_types"});
        else
          rc.type_mask |= 1U << *type;
      }
    }
  }
  return rc;
}

}  // namespace

Fleet Fleet::from_json(const json& doc, const std::string& source) {
  Reader r;
  Fleet fleet;
  if (!doc.is_object()) throw ValidationError(source, {{"(document)", "must be a JSON object"}});
  fleet.name = r.text(doc, "", "name").value_or("");

  if (const json* types = r.member(doc, "", "request_types")) {
    if (!types->is_array() || types->empty() || types->size() > kMaxRequestTypes) {
      r.errors.push_back({"request_types", "must be an array of 1 to " + std::to_string(kMaxRequestTypes) + " types"});
    } else {
      std::set<std::string> seen;
      for (std::size_t i = 0; i < types->size(); ++i) {
        const std::string path = "request_types[" + std::to_string(i) + "].";
        RequestType t;
        t.name = r.text((*types)[i], path, "name").value_or("");
        t.description = r.text((*types)[i], path, "description", false).value_or("");
        if (!t.name.empty() && !seen.insert(t.name).second) r.errors.push_back({path + "name", "duplicate type '" + t.name + "'"});
        fleet.types.push_back(std::move(t));
      }
    }
  }

  if (const json* classes = r.member(doc, "", "classes")) {
    if (!classes->is_array() || classes->empty()) {
      r.errors.push_back({"classes", "must be a non-empty array"});
    } else {
      for (std::size_t i = 0; i < classes->size(); ++i) {
        fleet.classes.push_back(read_class(r, (*classes)[i], "classes[" + std::to_string(i) + "].", fleet));
      }
    }
  }

  if (const json* e = r.member(doc, "", "energy", false)) {
    fleet.energy.friction_coefficient = r.positive(*e, "energy.", "friction_coefficient").value_or(0);
    fleet.energy.gravity_mps2 = r.positive(*e, "energy.", "gravity_mps2").value_or(0);
    fleet.energy.charging_time_s = r.positive(*e, "energy.", "charging_time_s").value_or(0);
    if (const json* k = r.member(*e, "energy.", "kinetic_term", false)) {
      if (!k->is_boolean()) r.errors.push_back({"energy.kinetic_term", "must be true or false"});
      else fleet.energy.kinetic_term = k->get<bool>();
    }
  }

  if (const json* m = r.member(doc, "", "hard_deadline_margin_s", false)) {
    if (!m->is_number() || m->get<double>() < 0.0 || m->get<double>() > 3600.0)
      r.errors.push_back({"hard_deadline_margin_s", "must be a number of seconds in [0, 3600]"});
    else
      fleet.hard_deadline_margin_s = m->get<double>();
  }

  if (!fleet.types.empty() && !fleet.classes.empty()) {
    std::uint32_t served = 0;
    for (const auto& c : fleet.classes) served |= c.type_mask;
    for (std::size_t t = 0; t < fleet.types.size(); ++t)
      if (!((served >> t) & 1U))
        r.errors.push_back({"request_types[" + std::to_string(t) + "]",
                            "type '" + fleet.types[t].name + "' is served by no class"});
  }
  if (!r.errors.empty()) throw ValidationError(source, std::move(r.errors));
  return fleet;
}

Fleet Fleet::load(const std::filesystem::path& path) { return from_json(read_json_file(path), path.string()); }

json Fleet::to_json() const {
  json doc;
  doc["name"] = name;
  for (const auto& t : types) doc["request_types"].push_back({{"name", t.name}, {"description", t.description}});
  for (const auto& c : classes) {
    json served = json::array();
    for (std::size_t t = 0; t < types.size(); ++t)
      if (c.serves(static_cast<TypeId>(t))) served.push_back(types[t].name);
    doc["classes"].push_back({{"name", c.name}, {"start_dock", c.start_dock}, {"speed_mps", c.speed_mps},
                              {"capacity_kg", c.capacity_kg}, {"initial_energy_j", c.initial_energy_j},
                              {"weight_kg", c.weight_kg},
                              {"travel",
                               {{"fixed_s", c.travel.expected.fixed_s}, {"pace", c.travel.expected.pace},
                                {"bound_fixed_s", c.travel.bound.fixed_s}, {"bound_pace", c.travel.bound.pace},
                                {"dock_exit_s", c.travel.expected.dock_exit_s},
                                {"bound_dock_exit_s", c.travel.bound.dock_exit_s}}},
                              {"energy_factor", c.energy_factor},
                              {"robots", c.robot_count}, {"types", served}});
  }
  doc["energy"] = {{"friction_coefficient", energy.friction_coefficient},
                   {"gravity_mps2", energy.gravity_mps2},
                   {"kinetic_term", energy.kinetic_term},
                   {"charging_time_s", energy.charging_time_s}};
  doc["hard_deadline_margin_s"] = hard_deadline_margin_s;
  return doc;
}

void Fleet::check_against(const DistanceTable& map, const std::string& source) const {
  std::vector<FieldError> errors;
  for (std::size_t i = 0; i < classes.size(); ++i) {
    const LocationId dock = map.find(classes[i].start_dock);
    if (dock == kNoLocation || !map.is_dock(dock))
      errors.push_back({"classes[" + std::to_string(i) + "].start_dock",
                        "'" + classes[i].start_dock + "' is not a dock of the map"});
  }
  if (!errors.empty()) throw ValidationError(source, std::move(errors));
}

std::optional<TypeId> Fleet::find_type(std::string_view type_name) const {
  for (std::size_t t = 0; t < types.size(); ++t)
    if (types[t].name == type_name) return static_cast<TypeId>(t);
  return std::nullopt;
}

double Fleet::efficiency(int cls) const {
  return static_cast<double>(robot_class(cls).type_count()) / static_cast<double>(types.size());
}

std::size_t Fleet::robot_count() const {
  std::size_t n = 0;
  for (const auto& c : classes) n += static_cast<std::size_t>(c.robot_count);
  return n;
}

std::vector<RobotId> Fleet::robots() const {
  std::vector<RobotId> ids;
  ids.reserve(robot_count());
  for (std::size_t c = 0; c < classes.size(); ++c)
    for (int r = 0; r < classes[c].robot_count; ++r) ids.push_back({static_cast<int>(c), r});
  return ids;
}

bool Fleet::contains(RobotId id) const {
  return id.cls >= 0 && static_cast<std::size_t>(id.cls) < classes.size() && id.index >= 0 &&
         id.index < classes[static_cast<std::size_t>(id.cls)].robot_count;
}

}  // namespace hmr
