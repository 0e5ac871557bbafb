// What the live floor does to a robot's plan, fitted from live runs (experiments/hmr_fit_floor):
// how much longer or shorter each leg takes than planned, how much more energy it draws than
// eq. 3, and how long the fleet takes from a request's arrival to its award. The in-process
// simulator drives its robots through it (SimulationOptions::floor) to predict what the live
// fleet serves; without it, execution is the paper's ideal one (docs/model.md, "A simulator
// that predicts the floor").
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "hmr/fleet.hpp"
#include "hmr/time.hpp"

namespace hmr {

// Draws for one kind of leg, each a list of quantiles at the midpoints (i + 0.5) / n of its
// samples: how long it takes against the fleet file's expected time for it (the class's travel
// cold start: a ratio, or seconds past it) and how much energy it draws over eq. 3's. Against
// the cold start, not the live plan, so that the simulated robots may learn their travel times
// from the legs drawn, as the agents do, without the draws following what they learn.
struct FloorDraws {
  std::vector<double> time;
  std::vector<double> energy_ratio;
  std::size_t legs = 0;  // it was fitted from
};

// One class's legs, by kind: they differ in kind, not only in length. A leg out of a dock
// starts on a slot or parking place off the dock's point (its plan's dock exit is generous,
// its manoeuvres cost energy); a leg to a dock ends once a charging slot is free (a queue's
// wait, which does not grow with the leg as driving does: its time is seconds past the plan).
struct FloorClass {
  std::string name;         // the fleet class it was fitted for ("CL0")
  FloorDraws between_places;  // time: actual / expected
  FloorDraws from_dock;       // time: actual / expected
  FloorDraws to_dock;         // time: seconds past the expected
  std::size_t legs() const { return between_places.legs + from_dock.legs + to_dock.legs; }
};

struct FloorModel {
  std::string fleet;                   // the fleet's name
  std::vector<FloorClass> classes;     // in the fleet file's class order
  Millis award_delay = 0;              // median, a request's arrival to its award
  // How often a driving body reports to its robot (sim_world: every second of wall time, 20 s
  // of floor time at x20): the agents' monitoring acts at reports (docs/model.md). 0: never.
  Millis report_interval = 20000;
  std::size_t runs = 0;

  // Throws std::runtime_error naming the file and the field when it is not a floor model of
  // `fleet` (one entry per class, names matching, every list non-empty and rising, the
  // ratios positive).
  static FloorModel load(const std::string& path, const Fleet& fleet);
  void save(const std::string& path) const;
};

// `count` quantiles at the midpoints of `samples` (linear interpolation); empty if it is.
std::vector<double> midpoint_quantiles(std::vector<double> samples, std::size_t count);
// A draw from the distribution the quantiles describe (uniform between neighbouring ones).
double draw_quantile(const std::vector<double>& quantiles, std::mt19937_64& rng);

// One leg as a live agent logged it ("leg A -> B D m: ..., drove T s ...; U J (eq. 3: M J)").
struct FloorLeg {
  int cls = 0;
  bool from_dock = false, to_dock = false;
  double meters = 0, actual_s = 0;
  double used_j = 0, eq3_j = 0;
};

// The model of these legs and awards (arrival to award, seconds): `quantiles` per list; a kind
// of leg a class has none of takes its plan as it stands (ratio 1, no seconds past it, eq. 3).
FloorModel fit_floor(const Fleet& fleet, const std::vector<FloorLeg>& legs, const std::vector<double>& award_delays_s,
                     std::size_t runs, std::size_t quantiles = 40);

}  // namespace hmr
