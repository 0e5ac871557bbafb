#include "hmr/world/lanes.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "geometry.hpp"

namespace hmr::world {

namespace {

// The path resampled at `spacing`, with the direction to its right at every point: at a corner
// the bisector of the two segments, so the lane turns where the path does (zero at sharp turns).
struct Resampled {
  std::vector<Eigen::Vector2d> points;
  std::vector<Eigen::Vector2d> right;
  std::vector<double> along;  // distance along the path
  double length = 0.0;
};

Resampled resample(const std::vector<Eigen::Vector2d>& path, double spacing) {
  Resampled out;
  std::vector<Eigen::Vector2d>& points = out.points;
  std::vector<Eigen::Vector2d>& right = out.right;
  std::vector<double>& along = out.along;
  double& s = out.length;
  for (std::size_t k = 0; k + 1 < path.size(); ++k) {
    const Eigen::Vector2d d = path[k + 1] - path[k];
    const double len = d.norm();
    if (len < 1e-9) continue;
    const Eigen::Vector2d t = d / len;
    Eigen::Vector2d corner = t;
    if (!points.empty()) {
      const Eigen::Vector2d incoming(-right.back().y(), right.back().x());
      const Eigen::Vector2d bisector = incoming + t;
      // Turns sharper than 100° keep to the path: offsetting them would fold the lane over.
      corner = bisector.norm() > 2.0 * std::cos(50.0 * std::numbers::pi / 180.0) ? Eigen::Vector2d(bisector.normalized())
                                                                                  : Eigen::Vector2d::Zero();
      right.back() = Eigen::Vector2d(corner.y(), -corner.x());
    }
    const int pieces = std::max(1, static_cast<int>(std::ceil(len / spacing)));
    for (int i = points.empty() ? 0 : 1; i < pieces; ++i) {
      points.push_back(path[k] + d * (static_cast<double>(i) / pieces));
      right.emplace_back(t.y(), -t.x());
      along.push_back(s + len * i / pieces);
    }
    points.push_back(path[k + 1]);
    right.emplace_back(t.y(), -t.x());
    along.push_back(s + len);
    s += len;
  }
  return out;
}

}  // namespace

std::vector<Eigen::Vector2d> right_lane(const std::vector<Eigen::Vector2d>& path, const Walls& walls,
                                        const LaneParams& params, const std::vector<Eigen::Vector2d>& keep_out,
                                        double keep_out_m) {
  if (path.size() < 2 || params.offset_m <= 0.0) return path;
  const Resampled r = resample(path, params.spacing_m);
  const std::vector<Eigen::Vector2d>& points = r.points;
  const std::vector<Eigen::Vector2d>& right = r.right;
  const std::vector<double>& along = r.along;
  const double s = r.length;
  const std::size_t n = points.size();
  if (n < 3) return path;
  constexpr double kStep = 0.05;
  std::vector<double> offset(n, 0.0);
  const auto lane_point = [&](std::size_t i) { return Eigen::Vector2d(points[i] + offset[i] * right[i]); };
  const auto away = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    for (const Eigen::Vector2d& q : keep_out)
      if (segment_distance(q, a, b) < keep_out_m) return false;
    return true;
  };
  const auto point_clear = [&](std::size_t i) {
    return offset[i] <= 0.0 ||
           (walls.clearance(lane_point(i), params.clearance_m) >= params.clearance_m && away(lane_point(i), lane_point(i)));
  };
  for (std::size_t i = 1; i + 1 < n; ++i) {
    if (right[i].isZero()) continue;  // a sharp turn
    const double taper = std::min({1.0, along[i] / params.taper_m, (s - along[i]) / params.taper_m});
    offset[i] = std::floor(params.offset_m * taper / kStep) * kStep;
    while (offset[i] > 0.0 && !point_clear(i)) offset[i] = std::max(0.0, offset[i] - kStep);
  }
  // Limit the slope, then fall back wherever a lane point or segment is not clear, until stable.
  // Offsets only ever shrink, so this ends.
  for (bool changed = true; changed;) {
    changed = false;
    for (std::size_t i = 1; i < n; ++i)
      offset[i] = std::min(offset[i], offset[i - 1] + params.max_slope * (along[i] - along[i - 1]));
    for (std::size_t i = n - 1; i-- > 0;)
      offset[i] = std::min(offset[i], offset[i + 1] + params.max_slope * (along[i + 1] - along[i]));
    for (std::size_t i = 1; i + 1 < n; ++i)
      while (offset[i] > 0.0 && !point_clear(i)) {
        offset[i] = std::max(0.0, offset[i] - kStep);
        changed = true;
      }
    for (std::size_t i = 0; i + 1 < n; ++i) {
      if (offset[i] <= 0.0 && offset[i + 1] <= 0.0) continue;  // the path's own segment
      if (walls.segment_clear(lane_point(i), lane_point(i + 1), params.segment_clearance_m) &&
          away(lane_point(i), lane_point(i + 1)))
        continue;
      offset[i] = std::max(0.0, offset[i] - kStep);
      offset[i + 1] = std::max(0.0, offset[i + 1] - kStep);
      changed = true;
    }
  }
  std::vector<Eigen::Vector2d> lane;
  lane.reserve(n);
  for (std::size_t i = 0; i < n; ++i) lane.push_back(lane_point(i));
  return lane;
}

}  // namespace hmr::world
