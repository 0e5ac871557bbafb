#include "hmr/world/nonholonomic.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace hmr::world {
namespace {

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

}  // namespace

double turn_time(double heading_offset, const BodyLimits& limits, const TrackingParams& params) {
  return std::max(params.min_turn_time_s, std::abs(heading_offset) / limits.max_yaw_rate_rps);
}

UnicycleCommand track(double yaw, const Eigen::Vector2d& u, const Eigen::Vector2d& facing, const BodyLimits& limits,
                      const TrackingParams& params) {
  UnicycleCommand c;
  const double speed = u.norm();
  const Eigen::Vector2d& towards = speed < 0.02 ? facing : u;
  if (towards.squaredNorm() < 1e-6) return c;
  const double theta = wrap_angle(std::atan2(towards.y(), towards.x()) - yaw);
  c.omega = theta / turn_time(theta, limits, params);
  if (speed >= 0.02) c.v = speed * std::max(0.0, std::cos(theta));
  return c;
}

double tracking_error_per_speed(double heading_offset, const BodyLimits& limits, const TrackingParams& params, double dt) {
  // Robot at the origin heading along x; u of unit speed at angle θ. Linear in |u|: the heading
  // evolves independently of the speed, and both trajectories scale with it.
  BodyLimits free = limits;
  free.max_speed_mps = 1.0;
  const Eigen::Vector2d u(std::cos(heading_offset), std::sin(heading_offset));
  Pose pose;
  double worst = 0.0;
  for (int k = 1; k <= 400; ++k) {
    const UnicycleCommand c = track(pose.yaw, u, u, free, params);
    pose = integrate_arc(pose, c.v, c.omega, dt);
    worst = std::max(worst, (pose.position - u * (k * dt)).norm());
    // Once aligned, both move in parallel at the same speed and the gap no longer changes.
    if (std::abs(wrap_angle(heading_offset - pose.yaw)) < 1e-9) break;
  }
  return worst;
}

double trackable_speed(double heading_offset, const BodyLimits& limits, const TrackingParams& params, double dt) {
  const double e = tracking_error_per_speed(heading_offset, limits, params, dt);
  if (e * limits.max_speed_mps <= params.turn_error_m()) return limits.max_speed_mps;
  return params.turn_error_m() / e;
}

std::vector<Eigen::Vector2d> trackable_polygon(const BodyLimits& limits, const TrackingParams& params, double dt) {
  const int n = std::max(2, params.polygon_sectors);
  std::vector<Eigen::Vector2d> pts;  // from -π to π, counter-clockwise; ±π is one vertex
  for (int k = -n; k < n; ++k) {
    const double a = std::numbers::pi * k / n;
    pts.push_back(trackable_speed(a, limits, params, dt) * Eigen::Vector2d(std::cos(a), std::sin(a)));
  }
  // Pull in both ends of every edge that leaves the set, and drop reflex vertices, until the
  // polygon is convex and inside. Shrinking moves points towards the origin, and the set holds
  // the segment from the origin to each of its points (it is star-shaped), so this ends.
  const auto inside = [&](const Eigen::Vector2d& p) {
    const double r = p.norm();
    return r < 1e-12 || r <= trackable_speed(std::atan2(p.y(), p.x()), limits, params, dt) * (1.0 + 1e-9);
  };
  for (bool changed = true; changed;) {
    changed = false;
    const std::size_t m = pts.size();
    std::vector<double> scale(m, 1.0);
    for (std::size_t i = 0; i < m; ++i) {
      const Eigen::Vector2d& a = pts[i];
      const Eigen::Vector2d& b = pts[(i + 1) % m];
      for (int s = 1; s < 16; ++s)
        if (!inside(a + (b - a) * (s / 16.0))) {
          scale[i] = scale[(i + 1) % m] = 0.98;
          changed = true;
          break;
        }
    }
    for (std::size_t i = 0; i < m; ++i) pts[i] *= scale[i];
    for (std::size_t i = 0; i < pts.size() && pts.size() > 3;) {
      const std::size_t k = pts.size();
      if (cross(pts[i] - pts[(i + k - 1) % k], pts[(i + 1) % k] - pts[i]) < 0.0) {
        pts.erase(pts.begin() + static_cast<std::ptrdiff_t>(i));
        changed = true;
      } else {
        ++i;
      }
    }
  }
  return pts;
}

}  // namespace hmr::world
