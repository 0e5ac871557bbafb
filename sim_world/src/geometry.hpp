// Small plane geometry shared by the world's parts.
#pragma once

#include <algorithm>
#include <vector>

#include <Eigen/Core>

namespace hmr::world {

inline Eigen::Vector2d normalized_or_zero(const Eigen::Vector2d& v) {
  const double n = v.norm();
  return n > 1e-9 ? Eigen::Vector2d(v / n) : Eigen::Vector2d::Zero();
}

inline double path_length(const std::vector<Eigen::Vector2d>& path) {
  double length = 0.0;
  for (std::size_t k = 1; k < path.size(); ++k) length += (path[k] - path[k - 1]).norm();
  return length;
}

// Distance from p to the segment ab.
inline double segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len_sq = ab.squaredNorm();
  const double t = len_sq > 1e-18 ? std::clamp((p - a).dot(ab) / len_sq, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

// Appends `more` to `path`, skipping a repeated joint.
inline void append(std::vector<Eigen::Vector2d>& path, const std::vector<Eigen::Vector2d>& more) {
  for (const Eigen::Vector2d& q : more)
    if (path.empty() || (q - path.back()).norm() > 1e-9) path.push_back(q);
}

}  // namespace hmr::world
