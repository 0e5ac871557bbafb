// Seeded random worlds, robot classes, requests and schedules for property tests.
#pragma once

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "hmr/distance_table.hpp"
#include "hmr/fleet.hpp"
#include "hmr/schedule.hpp"

namespace hmr::test {

class RandomCase {
 public:
  explicit RandomCase(std::uint64_t seed) : rng_(seed) {}

  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }
  std::size_t index(std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_); }
  bool chance(double p) { return uniform(0, 1) < p; }

  DistanceTable world() {
    const std::size_t n = 3 + index(6);
    std::vector<std::string> names;
    std::vector<bool> docks;
    std::vector<std::pair<double, double>> xy;
    for (std::size_t i = 0; i < n; ++i) {
      names.push_back("P" + std::to_string(i));
      docks.push_back(i == 0 || chance(0.2));
      xy.push_back({uniform(0, 52), uniform(0, 25)});
    }
    std::vector<double> meters;
    for (auto [x1, y1] : xy)
      for (auto [x2, y2] : xy) meters.push_back(std::hypot(x1 - x2, y1 - y2));
    return DistanceTable(names, docks, meters);
  }

  RobotClass robot_class() {
    RobotClass c;
    c.name = "R";
    c.start_dock = "P0";
    c.speed_mps = uniform(0.5, 1.5);
    c.capacity_kg = uniform(10, 95);
    c.initial_energy_j = uniform(800, 7000);
    c.weight_kg = uniform(60, 90);
    c.robot_count = 1;
    c.type_mask = chance(0.9) ? 0b1 : 0b10;
    return c;
  }

  ServiceRequest random_request(RequestId id, const DistanceTable& map, Millis now, double capacity) {
    ServiceRequest r;
    r.id = id;
    r.pickup = static_cast<LocationId>(index(map.size()));
    r.dropoff = static_cast<LocationId>(index(map.size()));
    r.type = 0;
    r.demand_kg = uniform(0, capacity * 0.6);
    r.earliest = now + seconds_to_millis(chance(0.5) ? 0 : uniform(0, 120));
    r.deadline = r.earliest + seconds_to_millis(uniform(10, 400));
    r.constraint = chance(0.5) ? TimeConstraint::hard : TimeConstraint::soft;
    return r;
  }

  // A random order of the SRL's stops with every pickup before its drop-off.
  std::vector<Stop> random_sequence(const std::vector<ScheduledRequest>& srl) {
    std::vector<Stop> pending;
    for (std::size_t i = 0; i < srl.size(); ++i)
      pending.push_back({static_cast<std::uint16_t>(i), srl[i].picked_up ? StopKind::dropoff : StopKind::pickup});
    std::vector<Stop> out;
    while (!pending.empty()) {
      const std::size_t k = index(pending.size());
      out.push_back(pending[k]);
      if (pending[k].kind == StopKind::pickup)
        pending[k].kind = StopKind::dropoff;
      else
        pending.erase(pending.begin() + static_cast<std::ptrdiff_t>(k));
    }
    return out;
  }

 private:
  std::mt19937_64 rng_;
};

}  // namespace hmr::test
