// The non-holonomic adaptation of ORCA, after Alonso-Mora et al., "Optimal reciprocal collision
// avoidance for multiple non-holonomic robots" (DARS 2010).
//
// Collision avoidance chooses a holonomic velocity u; the unicycle tracks it with a feedback
// law: turn at ω = θ/T towards u's heading (θ: the heading offset, T = max(T_min, |θ|/ω_max)) and
// drive at v = |u|·max(0, cos θ). Held for a while, u is followed within a distance that grows
// linearly with |u|: e(θ)·|u|. The velocities whose e(θ)·|u| ≤ ε are "trackable"; avoidance picks
// only those and uses bodies enlarged by ε, so that the true discs stay apart when the enlarged
// holonomic ones do. NH-ORCA gives e(θ) in closed form for an open-loop law; here e(θ) is
// computed for this discrete feedback law itself, step by step, so the bound is exact for the
// controller the world runs.
//
// Speeding up lags behind too, by (|u| − v)²/2a; a share of ε bounds it (a hard constraint on the
// forward component of u, see World). Braking is not bounded this way (stopping must always be
// allowed); it is strong, and the world's final check covers what is left.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "hmr/world/body.hpp"

namespace hmr::world {

struct TrackingParams {
  double error_bound_m = 0.1;     // ε: the effective radius is the body radius plus this
  double accel_share = 0.2;       // the part of ε left to the lag of speeding up
  double min_turn_time_s = 0.15;  // T_min: three steps of 50 ms
  int polygon_sectors = 12;       // vertices of the trackable polygon at multiples of π / this

  double turn_error_m() const { return error_bound_m * (1.0 - accel_share); }
  double accel_error_m() const { return error_bound_m * accel_share; }
};

// T for a heading offset θ.
double turn_time(double heading_offset, const BodyLimits& limits, const TrackingParams& params);

// The unicycle command tracking u (no limits applied). A (near) zero u stops the robot and turns
// it on the spot towards `facing` (if not zero): a disc turning in place sweeps no new space, and
// it saves the turn once the way opens.
struct UnicycleCommand {
  double v = 0.0;
  double omega = 0.0;
};
UnicycleCommand track(double yaw, const Eigen::Vector2d& u, const Eigen::Vector2d& facing, const BodyLimits& limits,
                      const TrackingParams& params);

// e(θ): the largest distance, over the steps of `dt`, between the unicycle tracking a fixed u of
// unit speed from heading offset θ and the holonomic trajectory u·t.
double tracking_error_per_speed(double heading_offset, const BodyLimits& limits, const TrackingParams& params, double dt);
// Largest |u| tracked within the turning share of ε from heading offset θ, capped at max speed.
double trackable_speed(double heading_offset, const BodyLimits& limits, const TrackingParams& params, double dt);

// A convex polygon inside the trackable set, in the robot frame (x forward), counter-clockwise:
// vertices on the set's boundary at the sector angles, pulled in where an edge would leave the
// set (it is not convex everywhere), so every velocity of the polygon is trackable.
std::vector<Eigen::Vector2d> trackable_polygon(const BodyLimits& limits, const TrackingParams& params, double dt);

}  // namespace hmr::world
