// A robot body: a disc driven as a unicycle (x, y, yaw; forward speed v, yaw rate ω).
#pragma once

#include <Eigen/Core>

#include "hmr/fleet.hpp"

namespace hmr::world {

struct Pose {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  // world metres
  double yaw = 0.0;                                    // radians, 0 along +x, counter-clockwise
};

struct BodyLimits {
  double max_speed_mps = 1.0;     // the class's cruise speed (speed_mps of the fleet file)
  double max_accel_mps2 = 1.0;    // speeding up
  double max_decel_mps2 = 2.0;    // braking: stronger than speeding up, as on real drives
  double max_yaw_rate_rps = 2.0;
  double radius_m = 0.3;          // the body disc

  // The class's speed, the defaults for the rest.
  static BodyLimits for_class(const RobotClass& cls);
};

// Wraps an angle to (-π, π].
double wrap_angle(double a);

// Exact motion under constant (v, ω) for `dt` seconds: a circular arc, or a segment when ω = 0.
// Written with the chord (length v·dt·sinc(ω·dt/2), heading yaw + ω·dt/2) so that it stays exact
// and well conditioned as ω goes to 0; composing two steps gives the one long step.
Pose integrate_arc(const Pose& start, double v, double omega, double dt);

class Body {
 public:
  Body(const Pose& start, const BodyLimits& limits) : pose_(start), limits_(limits) {}

  const Pose& pose() const { return pose_; }
  const Eigen::Vector2d& position() const { return pose_.position; }
  double speed() const { return v_; }        // forward speed, never negative (no reversing)
  double yaw_rate() const { return omega_; }
  // The planar velocity other robots see (what the fleet shares).
  Eigen::Vector2d velocity() const;
  const BodyLimits& limits() const { return limits_; }
  void set_max_speed(double mps) { limits_.max_speed_mps = mps; }

  // What the drive achieves over one step of `dt` when asked for (v, ω): speed within
  // [0, max_speed] and reachable from the current speed with the acceleration limits, yaw rate
  // within ±max_yaw_rate.
  Eigen::Vector2d limit(double v, double omega, double dt) const;
  // Drives (v, ω), limited, for `dt` along the exact arc.
  void drive(double v, double omega, double dt);
  // Places the body as given (the world uses this to commit a step or an emergency stop).
  void set_state(const Pose& pose, double v, double omega);

 private:
  Pose pose_;
  BodyLimits limits_;
  double v_ = 0.0;
  double omega_ = 0.0;
};

}  // namespace hmr::world
