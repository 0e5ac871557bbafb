#include "hmr/world/body.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

namespace hmr::world {

BodyLimits BodyLimits::for_class(const RobotClass& cls) {
  BodyLimits limits;
  limits.max_speed_mps = cls.speed_mps;
  return limits;
}

double wrap_angle(double a) {
  a = std::remainder(a, 2.0 * std::numbers::pi);  // [-π, π]
  return a <= -std::numbers::pi ? a + 2.0 * std::numbers::pi : a;
}

Pose integrate_arc(const Pose& start, double v, double omega, double dt) {
  const double half = 0.5 * omega * dt;
  // sin(h)/h, with its Taylor series where the quotient loses precision.
  const double sinc = std::abs(half) < 1e-4 ? 1.0 - half * half / 6.0 : std::sin(half) / half;
  const Eigen::Rotation2Dd chord_heading(start.yaw + half);
  Pose end;
  end.position = start.position + chord_heading * Eigen::Vector2d(v * dt * sinc, 0.0);
  end.yaw = wrap_angle(start.yaw + omega * dt);
  return end;
}

Eigen::Vector2d Body::velocity() const { return v_ * Eigen::Vector2d(std::cos(pose_.yaw), std::sin(pose_.yaw)); }

Eigen::Vector2d Body::limit(double v, double omega, double dt) const {
  const double lo = std::max(0.0, v_ - limits_.max_decel_mps2 * dt);
  const double hi = std::min(limits_.max_speed_mps, v_ + limits_.max_accel_mps2 * dt);
  // Above a lowered max speed (battery empty) the body brakes as hard as it can.
  const double speed = lo > hi ? lo : std::clamp(v, lo, hi);
  return {speed, std::clamp(omega, -limits_.max_yaw_rate_rps, limits_.max_yaw_rate_rps)};
}

void Body::drive(double v, double omega, double dt) {
  const Eigen::Vector2d c = limit(v, omega, dt);
  set_state(integrate_arc(pose_, c.x(), c.y(), dt), c.x(), c.y());
}

void Body::set_state(const Pose& pose, double v, double omega) {
  pose_ = pose;
  v_ = v;
  omega_ = omega;
}

}  // namespace hmr::world
