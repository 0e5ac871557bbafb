// A Simple Temporal Network (Dechter et al. 1991) over integer milliseconds, solved with
// Floyd-Warshall as in the paper (section 4.2). Time point 0 is the origin Z.
#pragma once

#include <cstddef>
#include <vector>

#include "hmr/time.hpp"

namespace hmr {

class SimpleTemporalNetwork {
 public:
  explicit SimpleTemporalNetwork(std::size_t time_points);

  std::size_t size() const { return n_; }
  // lower ≤ t_to − t_from ≤ upper; use -kNever / kNever for an open side. Constraints on the
  // same pair intersect.
  void constrain(std::size_t from, std::size_t to, Millis lower, Millis upper);

  // All-pairs shortest paths on the distance graph, O(n³). Returns consistency (no negative
  // cycle). Afterwards earliest/latest give each point's window relative to the origin.
  bool solve();
  bool consistent() const { return consistent_; }
  Millis earliest(std::size_t point) const { return -at(point, 0); }
  Millis latest(std::size_t point) const { return at(0, point); }

 private:
  Millis& at(std::size_t from, std::size_t to) { return d_[from * n_ + to]; }
  Millis at(std::size_t from, std::size_t to) const { return d_[from * n_ + to]; }

  std::size_t n_;
  std::vector<Millis> d_;  // distance graph: d(u,v) is the tightest known bound on t_v − t_u
  bool consistent_ = false;
};

}  // namespace hmr
