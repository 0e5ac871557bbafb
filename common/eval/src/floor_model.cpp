#include "hmr/eval/floor_model.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace hmr {

namespace {

using json = nlohmann::json;

json rounded(const std::vector<double>& values) {
  json out = json::array();
  for (double v : values) out.push_back(std::round(v * 1000.0) / 1000.0);
  return out;
}

std::vector<double> quantile_list(const json& j, const std::string& where, bool positive) {
  if (!j.is_array() || j.empty()) throw std::runtime_error(where + ": a non-empty list of numbers is required");
  std::vector<double> out;
  for (const json& v : j) {
    if (!v.is_number() || (positive && !(v.get<double>() > 0.0)))
      throw std::runtime_error(where + (positive ? ": every value must be a number > 0" : ": every value must be a number"));
    out.push_back(v.get<double>());
  }
  if (!std::is_sorted(out.begin(), out.end())) throw std::runtime_error(where + ": quantiles must be in rising order");
  return out;
}

}  // namespace

std::vector<double> midpoint_quantiles(std::vector<double> samples, std::size_t count) {
  if (samples.empty() || count == 0) return {};
  std::sort(samples.begin(), samples.end());
  std::vector<double> out;
  out.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const double at = (static_cast<double>(i) + 0.5) / static_cast<double>(count) * static_cast<double>(samples.size() - 1);
    const auto below = static_cast<std::size_t>(std::floor(at));
    const std::size_t above = std::min(below + 1, samples.size() - 1);
    out.push_back(samples[below] + (samples[above] - samples[below]) * (at - static_cast<double>(below)));
  }
  return out;
}

double draw_quantile(const std::vector<double>& quantiles, std::mt19937_64& rng) {
  if (quantiles.empty()) return 1.0;
  if (quantiles.size() == 1) return quantiles.front();
  const double at = std::uniform_real_distribution<double>(0.0, 1.0)(rng) * static_cast<double>(quantiles.size() - 1);
  const auto below = std::min(static_cast<std::size_t>(at), quantiles.size() - 2);
  return quantiles[below] + (quantiles[below + 1] - quantiles[below]) * (at - static_cast<double>(below));
}

FloorModel fit_floor(const Fleet& fleet, const std::vector<FloorLeg>& legs, const std::vector<double>& award_delays_s,
                     std::size_t runs, std::size_t quantiles) {
  FloorModel model;
  model.fleet = fleet.name;
  model.runs = runs;
  struct Samples {
    std::vector<double> time, energy;
  };
  const auto draws = [&](const Samples& s, double as_planned) {
    FloorDraws d;
    d.legs = s.time.size();
    d.time = s.time.empty() ? std::vector<double>{as_planned} : midpoint_quantiles(s.time, quantiles);
    d.energy_ratio = s.energy.empty() ? std::vector<double>{1.0} : midpoint_quantiles(s.energy, quantiles);
    return d;
  };
  for (std::size_t c = 0; c < fleet.classes.size(); ++c) {
    const RobotClass& cls = fleet.classes[c];
    Samples between, from, to;
    for (const FloorLeg& leg : legs) {
      if (leg.cls != static_cast<int>(c) || !(leg.meters > 0.0) || !(leg.actual_s > 0.0)) continue;
      const double expected = millis_to_seconds(cls.travel.expected.at(leg.meters, cls.speed_mps, leg.from_dock));
      Samples& kind = leg.to_dock ? to : leg.from_dock ? from : between;
      kind.time.push_back(leg.to_dock ? leg.actual_s - expected : leg.actual_s / expected);
      if (leg.eq3_j > 0.0 && leg.used_j > 0.0) kind.energy.push_back(leg.used_j / leg.eq3_j);
    }
    model.classes.push_back({fleet.classes[c].name, draws(between, 1.0), draws(from, 1.0), draws(to, 0.0)});
  }
  if (!award_delays_s.empty()) model.award_delay = seconds_to_millis(midpoint_quantiles(award_delays_s, 1).front());
  return model;
}

FloorModel FloorModel::load(const std::string& path, const Fleet& fleet) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read floor model " + path);
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    throw std::runtime_error(path + ": not JSON (" + e.what() + ")");
  }
  FloorModel model;
  model.fleet = j.value("fleet", "");
  model.runs = j.value("runs", 0U);
  if (!j.contains("award_delay_s") || !j["award_delay_s"].is_number() || j["award_delay_s"].get<double>() < 0)
    throw std::runtime_error(path + ": award_delay_s: a number of seconds >= 0 is required");
  model.award_delay = seconds_to_millis(j["award_delay_s"].get<double>());
  if (j.contains("report_interval_s")) {
    if (!j["report_interval_s"].is_number() || !(j["report_interval_s"].get<double>() > 0))
      throw std::runtime_error(path + ": report_interval_s: a number of seconds > 0 is required");
    model.report_interval = seconds_to_millis(j["report_interval_s"].get<double>());
  }
  const json& classes = j.value("classes", json::array());
  if (classes.size() != fleet.classes.size())
    throw std::runtime_error(path + ": classes: " + std::to_string(fleet.classes.size()) + " entries (fleet " +
                             fleet.name + ") are required, it has " + std::to_string(classes.size()));
  for (std::size_t c = 0; c < classes.size(); ++c) {
    const std::string where = path + ": classes[" + std::to_string(c) + "]";
    FloorClass fc;
    fc.name = classes[c].value("name", "");
    if (fc.name != fleet.classes[c].name)
      throw std::runtime_error(where + ".name: '" + fc.name + "' where the fleet has '" + fleet.classes[c].name + "'");
    const auto kind = [&](const char* name, bool ratio) {
      const std::string at = where + "." + name;
      const json& k = classes[c].value(name, json());
      if (!k.is_object()) throw std::runtime_error(at + ": an object with time and energy_ratio is required");
      FloorDraws d;
      d.legs = k.value("legs", std::size_t{0});
      d.time = quantile_list(k.value("time", json()), at + ".time", ratio);
      d.energy_ratio = quantile_list(k.value("energy_ratio", json()), at + ".energy_ratio", true);
      return d;
    };
    fc.between_places = kind("between_places", true);
    fc.from_dock = kind("from_dock", true);
    fc.to_dock = kind("to_dock", false);
    model.classes.push_back(std::move(fc));
  }
  return model;
}

void FloorModel::save(const std::string& path) const {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write floor model " + path);
  // A kind of leg to a line: the file reads as a table, and a refit shows as a diff of lines.
  const auto kind = [](const FloorDraws& d) {
    return json{{"legs", d.legs}, {"time", rounded(d.time)}, {"energy_ratio", rounded(d.energy_ratio)}}.dump();
  };
  out << "{\n  \"fleet\": " << json(fleet).dump() << ",\n  \"runs\": " << runs
      << ",\n  \"award_delay_s\": " << json(std::round(millis_to_seconds(award_delay) * 1000.0) / 1000.0).dump()
      << ",\n  \"report_interval_s\": " << json(millis_to_seconds(report_interval)).dump() << ",\n  \"classes\": [\n";
  for (std::size_t c = 0; c < classes.size(); ++c) {
    const FloorClass& fc = classes[c];
    out << "    {\"name\": " << json(fc.name).dump() << ",\n     \"between_places\": " << kind(fc.between_places)
        << ",\n     \"from_dock\": " << kind(fc.from_dock) << ",\n     \"to_dock\": " << kind(fc.to_dock) << "}"
        << (c + 1 < classes.size() ? ",\n" : "\n");
  }
  out << "  ]\n}\n";
  if (!out) throw std::runtime_error("cannot write floor model " + path);
}

}  // namespace hmr
