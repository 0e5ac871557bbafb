#include "hmr/stn.hpp"

#include <algorithm>
#include <stdexcept>

namespace hmr {

SimpleTemporalNetwork::SimpleTemporalNetwork(std::size_t time_points)
    : n_(time_points), d_(time_points * time_points, kNever) {
  if (time_points == 0) throw std::invalid_argument("an STN needs at least the origin");
  for (std::size_t i = 0; i < n_; ++i) at(i, i) = 0;
}

void SimpleTemporalNetwork::constrain(std::size_t from, std::size_t to, Millis lower, Millis upper) {
  if (from >= n_ || to >= n_) throw std::out_of_range("STN time point out of range");
  // t_to − t_from ≤ upper is the edge from→to; t_from − t_to ≤ −lower is the edge to→from.
  if (upper < kNever) at(from, to) = std::min(at(from, to), upper);
  if (lower > -kNever) at(to, from) = std::min(at(to, from), -lower);
}

bool SimpleTemporalNetwork::solve() {
  for (std::size_t k = 0; k < n_; ++k) {
    for (std::size_t i = 0; i < n_; ++i) {
      const Millis ik = at(i, k);
      if (ik >= kNever) continue;
      for (std::size_t j = 0; j < n_; ++j) {
        const Millis kj = at(k, j);
        if (kj >= kNever) continue;
        if (ik + kj < at(i, j)) at(i, j) = ik + kj;
      }
    }
  }
  consistent_ = true;
  for (std::size_t i = 0; i < n_; ++i)
    if (at(i, i) < 0) consistent_ = false;
  return consistent_;
}

}  // namespace hmr
