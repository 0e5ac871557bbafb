// Small hand-checkable worlds for the allocation-core tests.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "hmr/distance_table.hpp"
#include "hmr/fleet.hpp"
#include "hmr/request.hpp"

namespace hmr::test {

// Points on a straight corridor; the distance is the difference of their positions (metres).
inline DistanceTable corridor(const std::vector<std::pair<std::string, double>>& points,
                              const std::vector<std::string>& docks) {
  std::vector<std::string> names;
  std::vector<bool> is_dock;
  std::vector<double> meters;
  for (const auto& [name, x] : points) {
    names.push_back(name);
    bool dock = false;
    for (const auto& d : docks) dock = dock || d == name;
    is_dock.push_back(dock);
  }
  for (const auto& a : points)
    for (const auto& b : points) meters.push_back(std::abs(a.second - b.second));
  return DistanceTable(names, is_dock, meters);
}

// Dock at 0, A at 10 m, B at 30 m, C at 60 m, a second dock at 100 m.
inline DistanceTable line_world() {
  return corridor({{"Dock1", 0}, {"A", 10}, {"B", 30}, {"C", 60}, {"Dock2", 100}}, {"Dock1", "Dock2"});
}

// A robot class with round numbers: 2 m/s, 50 kg, 10 kg capacity, and g = 10 so that with
// μ = 0.02 every kilogram-metre costs 0.2 J and each leg starts with ½·M·4 J of kinetic energy.
inline RobotClass simple_class(double energy_j = 10000) {
  RobotClass c;
  c.name = "Test";
  c.start_dock = "Dock1";
  c.speed_mps = 2.0;
  c.capacity_kg = 10;
  c.initial_energy_j = energy_j;
  c.weight_kg = 50;
  c.robot_count = 1;
  c.type_mask = 0b11;  // T1 and T2
  return c;
}

inline EnergyParams simple_energy() {
  EnergyParams p;
  p.friction_coefficient = 0.02;
  p.gravity_mps2 = 10.0;
  p.charging_time_s = 300;
  return p;
}

inline ServiceRequest request(RequestId id, LocationId pickup, LocationId dropoff, double demand, double earliest_s,
                              double deadline_s, TimeConstraint tc = TimeConstraint::soft, TypeId type = 0) {
  ServiceRequest r;
  r.id = id;
  r.pickup = pickup;
  r.dropoff = dropoff;
  r.type = type;
  r.demand_kg = demand;
  r.arrival = 0;
  r.earliest = seconds_to_millis(earliest_s);
  r.deadline = seconds_to_millis(deadline_s);
  r.constraint = tc;
  return r;
}

}  // namespace hmr::test

namespace hmr::test {

// A 60 m corridor with the three docks the shipped fleets start from and eight service points.
inline DistanceTable hospital_corridor() {
  return corridor({{"Dock1", 0},
                   {"Reception", 4},
                   {"Emergency", 9},
                   {"Pharmacy", 15},
                   {"Dock2", 22},
                   {"Lab", 28},
                   {"WardA", 35},
                   {"WardB", 42},
                   {"Theatre", 50},
                   {"Store", 56},
                   {"Dock3", 60}},
                  {"Dock1", "Dock2", "Dock3"});
}

}  // namespace hmr::test
