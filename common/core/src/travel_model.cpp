#include "hmr/travel_model.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <vector>

#include <Eigen/Dense>

namespace hmr {

bool plans_alike(const TravelModel& a, const TravelModel& b, double speed_mps) {
  const auto close = [&](const LegTime& x, const LegTime& y) {
    for (const bool from_dock : {false, true}) {
      const auto tx = static_cast<double>(x.at(10.0, speed_mps, from_dock));
      const auto ty = static_cast<double>(y.at(10.0, speed_mps, from_dock));
      if (std::abs(tx - ty) > 0.02 * ty) return false;
    }
    return true;
  };
  return close(a.expected, b.expected) && close(a.bound, b.bound);
}

TravelEstimator::TravelEstimator(TravelModel cold_start, Options options)
    : cold_start_(cold_start), options_(options), model_(cold_start) {
  if (!cold_start.valid()) throw std::invalid_argument("travel model: fixed part must be >= 0 and pace in (0, 1]");
  if (options.window == 0 || options.min_legs == 0 || options.min_legs > options.window)
    throw std::invalid_argument("travel estimator: need 0 < min_legs <= window");
  if (!(options.bound_quantile >= 0.5 && options.bound_quantile <= 1.0))
    throw std::invalid_argument("travel estimator: bound quantile must be in [0.5, 1]");
  if (!(options.typical_quantile >= 0.5 && options.typical_quantile <= 1.0))
    throw std::invalid_argument("travel estimator: typical quantile must be in [0.5, 1]");
}

bool TravelEstimator::add(LegObservation leg) {
  if (!(leg.nominal_s > 0.0 && leg.actual_s > 0.0) || !std::isfinite(leg.actual_s)) return false;
  legs_.push_back(leg);
  if (legs_.size() > options_.window) legs_.pop_front();
  if (legs_.size() >= options_.min_legs) refit();
  return true;
}

namespace {

// The least-squares fit actual = fixed + [from a dock] dock_exit + slope × nominal over `legs`,
// with slope >= 1 (no leg beats the class speed on the distance), fixed, dock_exit >= 0, and
// dock_exit held at `dock_exit_s` when given. A parameter that would leave its range is held
// at its limit and the others fitted again (an active set over three parameters).
LegTime fit(const std::vector<LegObservation>& legs, std::optional<double> dock_exit_s) {
  constexpr int kFixed = 0, kDock = 1, kSlope = 2;
  std::array<std::optional<double>, 3> held{std::nullopt, dock_exit_s, std::nullopt};
  // Legs all of one length cannot tell the fixed part from the pace: the slope is then the
  // class speed's.
  double sum = 0, sum_sq = 0;
  for (const LegObservation& l : legs) sum += l.nominal_s, sum_sq += l.nominal_s * l.nominal_s;
  const double n = static_cast<double>(legs.size());
  if (sum_sq / n - (sum / n) * (sum / n) < 1e-9) held[kSlope] = 1.0;
  // Legs none of which (or all of which) left a dock cannot tell the dock exit from the fixed part.
  const auto docked = std::count_if(legs.begin(), legs.end(), [](const LegObservation& l) { return l.from_dock; });
  if (!held[kDock] && (docked == 0 || docked == static_cast<std::ptrdiff_t>(legs.size()))) held[kDock] = 0.0;
  Eigen::Vector3d x = Eigen::Vector3d::Zero();
  for (int round = 0; round < 4; ++round) {
    // Normal equations over the free parameters, the held ones moved to the right-hand side.
    Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    for (const LegObservation& l : legs) {
      const Eigen::Vector3d row(1.0, l.from_dock ? 1.0 : 0.0, l.nominal_s);
      double y = l.actual_s;
      for (int k = 0; k < 3; ++k)
        if (held[k]) y -= row[k] * *held[k];
      for (int i = 0; i < 3; ++i) {
        if (held[i]) continue;
        b[i] += row[i] * y;
        for (int j = 0; j < 3; ++j)
          if (!held[j]) a(i, j) += row[i] * row[j];
      }
    }
    for (int k = 0; k < 3; ++k)
      if (held[k]) a(k, k) = 1.0, b[k] = 0.0;
    x = a.ldlt().solve(b);
    for (int k = 0; k < 3; ++k)
      if (held[k]) x[k] = *held[k];
    bool moved = false;
    if (!held[kSlope] && x[kSlope] < 1.0) held[kSlope] = 1.0, moved = true;
    if (!held[kFixed] && x[kFixed] < 0.0) held[kFixed] = 0.0, moved = true;
    if (!held[kDock] && x[kDock] < 0.0) held[kDock] = 0.0, moved = true;
    if (!moved) break;
  }
  return {std::max(0.0, x[kFixed]), 1.0 / std::max(1.0, x[kSlope]), std::max(0.0, x[kDock])};
}

double seconds_at(const LegTime& t, const LegObservation& l) {
  return t.fixed_s + (l.from_dock ? t.dock_exit_s : 0.0) + l.nominal_s / t.pace;
}

// The q-quantile of `values` (reordered), nearest rank.
double quantile(std::vector<double>& values, double q) {
  const auto k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(values.size()))) - 1;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

}  // namespace

void TravelEstimator::refit() {
  const std::vector<LegObservation> all(legs_.begin(), legs_.end());
  const auto from_dock = static_cast<std::size_t>(
      std::count_if(all.begin(), all.end(), [](const LegObservation& l) { return l.from_dock; }));
  // The dock exit is learned once enough legs left a dock, and enough did not, to tell it from
  // the fixed part; until then it is the cold start's.
  const std::size_t enough = std::max<std::size_t>(3, options_.min_legs / 3);
  const bool learn_exit = from_dock >= enough && all.size() - from_dock >= enough;
  const std::optional<double> dock_exit =
      learn_exit ? std::nullopt : std::optional(cold_start_.expected.dock_exit_s);
  // actual / `t` of the legs from a dock (or not), for each leg of `all` in its group.
  const auto ratios_to = [&](const LegTime& t, bool docked) {
    std::vector<double> ratios;
    for (const LegObservation& l : all)
      if (l.from_dock == docked) ratios.push_back(l.actual_s / seconds_at(t, l));
    return ratios;
  };
  // The expected leg is the typical one: fitted again without the legs slower than
  // `typical_quantile` of actual / first fit in their group (a jam is not what a leg takes;
  // monitoring re-plans for it), so that a few long waits do not slow every plan.
  const LegTime first = fit(all, dock_exit);
  std::array<double, 2> cut{};
  for (const bool docked : {false, true}) {
    std::vector<double> ratios = ratios_to(first, docked);
    if (!ratios.empty()) cut[docked] = quantile(ratios, options_.typical_quantile);
  }
  std::vector<LegObservation> typical;
  for (const LegObservation& l : all)
    if (l.actual_s / seconds_at(first, l) <= cut[l.from_dock]) typical.push_back(l);
  const LegTime expected = fit(typical, dock_exit);
  // The bound: the expected time scaled by the `bound_quantile` of actual / expected, over the
  // legs not from a dock; the dock exit's bound makes a leg of the mean length from a dock take
  // its own group's quantile (until that group is learned, the same scale).
  std::vector<double> others = ratios_to(expected, false), docked = ratios_to(expected, true);
  const double q = others.empty() ? 1.0 : std::max(1.0, quantile(others, options_.bound_quantile));
  LegTime bound{expected.fixed_s * q, expected.pace / q, expected.dock_exit_s * q};
  if (learn_exit) {
    double mean_nominal = 0;
    for (const LegObservation& l : all)
      if (l.from_dock) mean_nominal += l.nominal_s / static_cast<double>(from_dock);
    const double q_dock = std::max(1.0, quantile(docked, options_.bound_quantile));
    const LegObservation typical_exit{mean_nominal, 0.0, true};
    bound.dock_exit_s = std::max(bound.dock_exit_s, q_dock * seconds_at(expected, typical_exit) -
                                                        (bound.fixed_s + mean_nominal / bound.pace));
  }
  if (all.size() < options_.confident_legs) {
    const LegTime& cold = cold_start_.bound;
    bound = {std::max(bound.fixed_s, cold.fixed_s), std::min(bound.pace, cold.pace),
             std::max(bound.dock_exit_s, cold.dock_exit_s)};
  }
  model_ = {expected, bound};
}

}  // namespace hmr
