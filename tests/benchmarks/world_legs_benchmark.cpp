// How fast the world's bodies drive the planner's legs (docs/world.md, "How fast the floor is"):
// robots tour random service points of the hospital, each leg the map's path at class speed, and
// every leg's time is set against the planner's d/v. `--mode solo` drives one robot of a class at
// a time (the physics: turns, corners, arrival); `--mode fleet` the whole fleet at once from its
// docks (the traffic too), all of it touring or `--touring N` of each class (a live run's traffic). Prints per class the median and p90 of time / (d/v), of the time over
// d/v and of the metered energy over eq. 3's; then the lateral acceleration, the top speed against
// the class's, the world's emergency stops and contacts.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <map>
#include <random>
#include <vector>

#include "hmr/energy.hpp"
#include "hmr/fleet.hpp"
#include "hmr/map.hpp"
#include "hmr/process/command_line.hpp"
#include "hmr/world/world.hpp"

namespace {

using hmr::world::World;

struct Leg {
  double nominal_s, actual_s;
  double planned_j, metered_j;  // the planner's eq. 3 for the leg, and what the world's meter charged
  bool urgent;
};

struct Tour {
  hmr::LocationId at;
  hmr::LocationId to;
  hmr::Millis started = 0;
  double used_at_start_j = 0;
  std::uint64_t command = 0;
  bool urgent = false;
};

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
}

std::size_t contacts(const World& world) {
  std::size_t n = 0;
  const double r = world.params().body_radius_m;
  const auto& s = world.states();
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j)
      if ((s[i].pose.position - s[j].pose.position).norm() < 2.0 * r - 1e-9) ++n;
  return n;
}

class Touring {
 public:
  // Each leg is urgent (World::follow) with probability `urgent_share`, drawn apart from the
  // tours, so that the tours are the same whatever the share.
  Touring(const hmr::Map& map, const hmr::Fleet& fleet, std::uint64_t seed, double urgent_share = 0.0)
      : map_(map), fleet_(fleet), energy_(fleet.energy), random_(seed), urgency_(seed + 1), urgent_share_(urgent_share) {
    for (hmr::LocationId l = 0; l < map.locations().size(); ++l)
      if (map.location(l).kind == hmr::LocationKind::service) services_.push_back(l);
  }

  // Sends `id` from where it stands (`at`) to a random other service point.
  void next(World& world, const hmr::RobotId& id, Tour& tour) {
    std::uniform_int_distribution<std::size_t> pick(0, services_.size() - 1);
    do tour.to = services_[pick(random_)];
    while (tour.to == tour.at);
    tour.started = world.time();
    tour.used_at_start_j = world.state(id).energy_used_j;
    tour.urgent = urgent_share_ > 0.0 && std::bernoulli_distribution(urgent_share_)(urgency_);
    world.follow(id, map_.path(tour.at, tour.to), fleet_.robot_class(id.cls).speed_mps, ++tour.command, tour.urgent);
  }

  // Records `id`'s leg once its command is done; true when it was.
  bool finished(const World& world, const hmr::RobotId& id, Tour& tour) {
    const auto& s = world.state(id);
    if (!s.done || s.command_id != tour.command) return false;
    const double v = fleet_.robot_class(id.cls).speed_mps;
    const double meters = map_.distances().meters(tour.at, tour.to);
    legs_[id.cls].push_back({meters / v, hmr::millis_to_seconds(world.time() - tour.started),
                             energy_.travel_energy(fleet_.robot_class(id.cls), meters, 0.0),
                             s.energy_used_j - tour.used_at_start_j, tour.urgent});
    tour.at = tour.to;
    return true;
  }

  hmr::LocationId random_service() {
    return services_[std::uniform_int_distribution<std::size_t>(0, services_.size() - 1)(random_)];
  }
  const std::map<int, std::vector<Leg>>& legs() const { return legs_; }

 private:
  const hmr::Map& map_;
  const hmr::Fleet& fleet_;
  hmr::EnergyModel energy_;
  std::mt19937_64 random_;
  std::mt19937_64 urgency_;
  double urgent_share_;
  std::vector<hmr::LocationId> services_;
  std::map<int, std::vector<Leg>> legs_;
};

// Where driving robots lose time against their class speed: each step of a leg adds
// dt · (1 − speed / class speed), put down to the first cause that holds (fleet mode).
enum Cause { setting_off, arriving, giving_way, stuck, behind_a_robot, avoiding, corners_and_the_rest, causes };
constexpr const char* kCauseNames[causes] = {"setting off (first 3 s)", "arriving (last 2 m)", "giving way", "stuck",
                                             "behind a slower robot", "avoiding (ORCA)", "corners, the rest"};

struct LostTime {
  std::map<std::pair<int, bool>, std::array<double, causes>> seconds;  // by class and urgency
  std::map<std::pair<int, bool>, double> driving_s;

  void observe(const World& world, const hmr::Fleet& fleet, const std::vector<Tour>& tours, const std::vector<char>& on) {
    const auto& states = world.states();
    const double dt = world.step_seconds();
    for (std::size_t i = 0; i < states.size(); ++i) {
      const auto& s = states[i];
      if (!on[i] || s.done || s.command != hmr::world::CommandKind::follow) continue;
      const double v = fleet.robot_class(s.id.cls).speed_mps;
      const std::pair<int, bool> key{s.id.cls, tours[i].urgent};
      driving_s[key] += dt;
      const double lost = dt * std::max(0.0, 1.0 - s.speed_mps / v);
      seconds[key][cause(states, i, world.time() - tours[i].started, v)] += lost;
    }
  }

 private:
  static Cause cause(const std::vector<hmr::world::RobotState>& states, std::size_t i, hmr::Millis elapsed, double v) {
    const auto& s = states[i];
    if (elapsed < 3000) return setting_off;
    if (s.remaining_m < 2.0) return arriving;
    if (s.giving_way) return giving_way;
    if (s.stuck) return stuck;
    const Eigen::Vector2d heading(std::cos(s.pose.yaw), std::sin(s.pose.yaw));
    for (std::size_t j = 0; j < states.size(); ++j) {
      if (j == i) continue;
      const Eigen::Vector2d rel = states[j].pose.position - s.pose.position;
      const double ahead = rel.dot(heading);
      const double aside = std::abs(rel.x() * heading.y() - rel.y() * heading.x());
      if (ahead > 0.0 && ahead < 3.0 && aside < 0.75 && states[j].speed_mps < v - 0.1) return behind_a_robot;
    }
    if ((s.avoiding_velocity - s.preferred_velocity).norm() > 0.2) return avoiding;
    return corners_and_the_rest;
  }
};

struct Counts {
  std::uint64_t emergency_stops = 0, passes = 0, steps = 0, contacts = 0, unfinished = 0;
  LostTime lost;
  std::vector<double> lateral_accel;  // |v·ω| of every moving body-step
  std::vector<double> top_speed_ratio;  // speed / class speed, the highest per robot

  void observe(const World& world, const hmr::Fleet& fleet) {
    const auto& states = world.states();
    top_speed_ratio.resize(std::max(top_speed_ratio.size(), states.size()), 0.0);
    for (std::size_t i = 0; i < states.size(); ++i) {
      const auto& s = states[i];
      if (s.speed_mps > 0.05) lateral_accel.push_back(std::abs(s.speed_mps * s.yaw_rate_rps));
      top_speed_ratio[i] = std::max(top_speed_ratio[i], s.speed_mps / fleet.robot_class(s.id.cls).speed_mps);
    }
  }
};

// One robot of each class in turn, `legs` legs each, from a random service point.
Counts run_solo(const hmr::Map& map, const hmr::Fleet& fleet, const hmr::world::WorldParams& params, Touring& touring,
                std::uint64_t legs) {
  Counts c;
  for (int cls = 0; cls < static_cast<int>(fleet.classes.size()); ++cls) {
    World world(map, fleet.energy, params);
    const hmr::RobotId id{cls, 0};
    Tour tour{touring.random_service(), 0};
    world.add_robot(id, fleet.robot_class(cls), {map.location(tour.at).position, 0.0});
    for (std::uint64_t k = 0; k < legs; ++k) {
      touring.next(world, id, tour);
      const hmr::Millis limit = world.time() + hmr::seconds_to_millis(600.0);
      while (!touring.finished(world, id, tour) && world.time() < limit) {
        world.step();
        c.observe(world, fleet);
      }
      if (world.time() >= limit) {
        ++c.unfinished;
        break;
      }
    }
    c.emergency_stops += world.stats().emergency_stops;
    c.passes += world.stats().passes;
    c.steps += world.stats().steps;
    std::fprintf(stderr, "solo %s: %llu legs\n", fleet.robot_class(cls).name.c_str(),
                 static_cast<unsigned long long>(legs));
  }
  return c;
}

// The whole fleet from its docks, the first `touring_per_class` robots of each class touring (0:
// all), the others staying on their docks, for `duration_s` of simulated time.
Counts run_fleet(const hmr::Map& map, const hmr::Fleet& fleet, const hmr::world::WorldParams& params,
                 Touring& touring, double duration_s, std::uint64_t touring_per_class) {
  Counts c;
  World world(map, fleet.energy, params);
  hmr::world::add_fleet(world, fleet);
  std::vector<Tour> tours;
  std::vector<char> tours_on;
  for (const auto& s : world.states()) {
    tours.push_back({map.find(fleet.robot_class(s.id.cls).start_dock), 0});
    tours_on.push_back(touring_per_class == 0 || static_cast<std::uint64_t>(s.id.index) < touring_per_class);
    if (tours_on.back()) touring.next(world, s.id, tours.back());
  }
  const hmr::Millis end = hmr::seconds_to_millis(duration_s);
  for (hmr::Millis report = 0; world.time() < end;) {
    world.step();
    c.observe(world, fleet);
    c.lost.observe(world, fleet, tours, tours_on);
    c.contacts += contacts(world);
    for (std::size_t i = 0; i < tours.size(); ++i) {
      const hmr::RobotId id = world.states()[i].id;
      if (tours_on[i] && touring.finished(world, id, tours[i])) touring.next(world, id, tours[i]);
    }
    if (world.time() >= report) {
      std::fprintf(stderr, "fleet: %.0f of %.0f s simulated\n", hmr::millis_to_seconds(world.time()), duration_s);
      report += hmr::seconds_to_millis(60.0);
    }
  }
  c.emergency_stops = world.stats().emergency_stops;
  c.passes = world.stats().passes;
  c.steps = world.stats().steps * world.size();
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  std::string fleet_file = std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json";
  std::string map_file = std::string(HMR_DATA_DIR) + "/maps/hospital.map";
  std::string mode = "solo", overtaking = "on";
  std::uint64_t legs = 200, seed = 1, touring_per_class = 0;
  double duration_s = 600.0, urgent_share = 0.0;
  hmr::CommandLine cli("hmr_world_legs_benchmark",
                       "How long the world's bodies take for the planner's legs, against d/v, per class.");
  cli.option("fleet", "FILE", "Fleet file", fleet_file);
  cli.option("map", "FILE", "Map file", map_file);
  cli.choice("mode", {"solo", "fleet"}, "One robot at a time, or the whole fleet at once", mode);
  cli.option("legs", "N", "Legs per class (solo)", legs);
  cli.option("duration", "S", "Simulated seconds (fleet)", duration_s);
  cli.option("touring", "N", "Robots of each class touring (fleet; 0: all, the others stay on their docks)",
             touring_per_class);
  cli.choice("overtaking", {"on", "off"}, "Whether robots pass slower ones (docs/world.md, \"Overtaking\")", overtaking);
  cli.option("urgent", "P", "Share of the legs driven urgent, with the right of way (fleet; 0 to 1)", urgent_share);
  cli.option("seed", "N", "Seed of the tours", seed);
  cli.parse_or_exit(argc, argv);
  try {
    const hmr::Map map = hmr::Map::load(map_file);
    hmr::Fleet fleet = hmr::Fleet::load(fleet_file);
    // Batteries that outlast the tours: charging is not what this measures.
    for (hmr::RobotClass& cls : fleet.classes) cls.initial_energy_j *= 1000.0;
    if (!(urgent_share >= 0.0 && urgent_share <= 1.0)) {
      std::fprintf(stderr, "hmr_world_legs_benchmark: --urgent must be within 0 and 1\n");
      return 2;
    }
    Touring touring(map, fleet, seed, urgent_share);
    hmr::world::WorldParams params;
    if (overtaking == "off") params.pass_offset_m = 0.0;
    const Counts c = mode == "solo" ? run_solo(map, fleet, params, touring, legs)
                                    : run_fleet(map, fleet, params, touring, duration_s, touring_per_class);
    std::printf("%s, seed %llu, overtaking %s, urgent legs %.2f\n", mode.c_str(), static_cast<unsigned long long>(seed),
                overtaking.c_str(), urgent_share);
    std::printf("%-12s %5s | %12s %5s %5s | %12s %10s | %13s %9s\n", "class", "legs", "t/(d/v) p50", "p90", "p95",
                "t-d/v p50 s", "p90 s", "J/planned p50", "p90");
    const auto print_row = [&](const std::string& name, const std::vector<Leg>& list, bool urgent) {
      std::vector<double> ratio, over, energy;
      for (const Leg& l : list) {
        if (l.nominal_s <= 0.0 || l.urgent != urgent) continue;
        ratio.push_back(l.actual_s / l.nominal_s);
        over.push_back(l.actual_s - l.nominal_s);
        energy.push_back(l.metered_j / l.planned_j);
      }
      std::printf("%-12s %5zu | %12.2f %5.2f %5.2f | %12.1f %10.1f | %13.2f %9.2f\n", name.c_str(), ratio.size(),
                  quantile(ratio, 0.5), quantile(ratio, 0.9), quantile(ratio, 0.95), quantile(over, 0.5),
                  quantile(over, 0.9), quantile(energy, 0.5), quantile(energy, 0.9));
    };
    for (const auto& [cls, list] : touring.legs()) {
      print_row(fleet.robot_class(cls).name, list, false);
      if (urgent_share > 0.0) print_row(fleet.robot_class(cls).name + " urgent", list, true);
    }
    if (!c.lost.seconds.empty()) {
      std::printf("\ntime lost against class speed, share of driving time, by cause:\n%-12s", "class");
      for (const char* name : kCauseNames) std::printf(" | %s", name);
      std::printf(" | all\n");
      for (const auto& [key, lost] : c.lost.seconds) {
        const std::string name = fleet.robot_class(key.first).name + (key.second ? " urgent" : "");
        std::printf("%-12s", name.c_str());
        double all = 0.0;
        for (int k = 0; k < causes; ++k) {
          all += lost[k];
          std::printf(" | %*.1f %%", static_cast<int>(std::strlen(kCauseNames[k])) - 2,
                      100.0 * lost[k] / c.lost.driving_s.at(key));
        }
        std::printf(" | %.1f %%\n", 100.0 * all / c.lost.driving_s.at(key));
      }
      std::printf("\n");
    }
    std::printf("lateral acceleration |v·ω|: p50 %.2f, p99 %.2f, max %.2f m/s²; top speed / class speed %.3f\n",
                quantile(c.lateral_accel, 0.5), quantile(c.lateral_accel, 0.99), quantile(c.lateral_accel, 1.0),
                quantile(c.top_speed_ratio, 1.0));
    std::printf("emergency stops %llu in %llu body-steps, overtakings %llu, contacts %llu, legs unfinished %llu\n",
                static_cast<unsigned long long>(c.emergency_stops), static_cast<unsigned long long>(c.steps),
                static_cast<unsigned long long>(c.passes),
                static_cast<unsigned long long>(c.contacts), static_cast<unsigned long long>(c.unfinished));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hmr_world_legs_benchmark: %s\n", e.what());
    return 1;
  }
  return 0;
}
