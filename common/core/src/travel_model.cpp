#include "hmr/travel_model.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace hmr {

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

// The least-squares line actual = fixed + slope × nominal over `legs`, with slope >= 1 (no leg
// beats the class speed on the distance) and fixed >= 0.
LegTime fit(const std::vector<LegObservation>& legs) {
  const double n = static_cast<double>(legs.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const LegObservation& l : legs) {
    sx += l.nominal_s;
    sy += l.actual_s;
    sxx += l.nominal_s * l.nominal_s;
    sxy += l.nominal_s * l.actual_s;
  }
  const double mx = sx / n, my = sy / n, var = sxx / n - mx * mx;
  // Legs all of one length cannot tell the two parts apart: the slope is then the class speed's.
  double slope = var > 1e-9 ? (sxy / n - mx * my) / var : 1.0;
  double fixed = my - slope * mx;
  if (slope < 1.0) {  // faster than the class speed on the distance: the time is in the fixed part
    slope = 1.0;
    fixed = my - mx;
  }
  if (fixed < 0.0) {  // the line through the origin
    fixed = 0.0;
    slope = std::max(1.0, sxy / sxx);
  }
  return {fixed, 1.0 / slope};
}

double seconds_at(const LegTime& t, double nominal_s) { return t.fixed_s + nominal_s / t.pace; }

// The q-quantile of `values` (reordered), nearest rank.
double quantile(std::vector<double>& values, double q) {
  const auto k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(values.size()))) - 1;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

}  // namespace

void TravelEstimator::refit() {
  const std::vector<LegObservation> all(legs_.begin(), legs_.end());
  // The expected leg is the typical one: fitted again without the legs slower than
  // `typical_quantile` of actual / first fit (a jam is not what a leg takes; monitoring re-plans
  // for it), so that a few long waits do not slow every plan.
  const LegTime first = fit(all);
  std::vector<double> ratios;
  ratios.reserve(all.size());
  for (const LegObservation& l : all) ratios.push_back(l.actual_s / seconds_at(first, l.nominal_s));
  std::vector<double> sorted = ratios;
  const double cut = quantile(sorted, options_.typical_quantile);
  std::vector<LegObservation> typical;
  for (std::size_t i = 0; i < all.size(); ++i)
    if (ratios[i] <= cut) typical.push_back(all[i]);
  const LegTime expected = fit(typical);
  // The bound: the expected time scaled by the `bound_quantile` of actual / expected, over all legs.
  ratios.clear();
  for (const LegObservation& l : all) ratios.push_back(l.actual_s / seconds_at(expected, l.nominal_s));
  const double q = std::max(1.0, quantile(ratios, options_.bound_quantile));
  model_ = {expected, {expected.fixed_s * q, expected.pace / q}};
}

}  // namespace hmr
