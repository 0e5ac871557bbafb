// Follows a waypoint path (world metres; consecutive points joined by straight segments) with a
// pure-pursuit preferred velocity: towards a point a speed-dependent distance ahead along the
// path, slowing before sharp turns and to a stop at the goal.
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>

namespace hmr::world {

struct FollowerParams {
  double arrival_tolerance_m = 0.15;  // the goal is reached within this of the last waypoint...
  double arrival_speed_mps = 0.05;    // ...and nearly stopped
  // Look-ahead L = clamp(min + per_speed · v, min, max). Short at low speed, so the robot cuts
  // corners by little where it slows down for them (near walls).
  double lookahead_min_m = 0.4;
  double lookahead_per_speed_s = 0.4;
  double lookahead_max_m = 1.0;
  double comfort_decel_mps2 = 0.8;  // of the speed profile before turns and the goal
  double goal_gain_per_s = 3.0;     // final approach: at most this × the distance left
  // Turns are taken at the speed that keeps v²·κ within this (κ: the path's turning over the
  // look-ahead, which is how tightly pure pursuit drives it), the comfort of a body carrying
  // supplies or a patient's things.
  double lateral_accel_mps2 = 1.0;
};

// Speed at which a path turning by `turn` radians within `length` metres is driven: the speed
// whose lateral acceleration on the arc of that curvature is `lateral_accel_mps2`, at most the
// cruise speed. Turns below 0.3 rad (lane changes, end points off a cell centre) do not slow.
double corner_speed(double turn, double length, double cruise_mps, double lateral_accel_mps2);

class PathFollower {
 public:
  PathFollower() = default;
  // `path` must not be empty. A single point is a goal to drive to.
  PathFollower(std::vector<Eigen::Vector2d> path, double cruise_mps, const FollowerParams& params = {});

  struct Guidance {
    Eigen::Vector2d velocity = Eigen::Vector2d::Zero();  // preferred holonomic velocity
    Eigen::Vector2d target = Eigen::Vector2d::Zero();    // the pursued point
    double remaining_m = 0.0;  // path length left from the robot's projection onto the path
    double off_path_m = 0.0;   // distance from the robot to that projection
    bool at_goal = false;      // within the arrival tolerance: stop here
  };
  // Advances the projection (never backwards) and gives the velocity wanted now.
  Guidance guide(const Eigen::Vector2d& position, double speed);

  // The point of the path ahead of the projection, up to `horizon` metres along it, nearest to
  // p, and the path's direction there: where another robot stands in this one's way.
  struct Nearest {
    Eigen::Vector2d point = Eigen::Vector2d::Zero();
    Eigen::Vector2d direction = Eigen::Vector2d::UnitX();
    double distance = 0.0;
  };
  Nearest nearest_ahead(const Eigen::Vector2d& p, double horizon) const;

  const std::vector<Eigen::Vector2d>& path() const { return path_; }
  // The path ahead of the projection, from the projection on.
  std::vector<Eigen::Vector2d> ahead() const;
  const Eigen::Vector2d& goal() const { return path_.back(); }
  double length() const { return cumulative_.back(); }
  double progress() const { return s_; }  // path length behind the projection
  double cruise() const { return cruise_; }
  bool empty() const { return path_.empty(); }

 private:
  Eigen::Vector2d point_at(double s) const;
  std::size_t segment_at(double s) const;
  // Projection of p onto segment k: parameter in [0, 1] and distance.
  std::pair<double, double> project(std::size_t k, const Eigen::Vector2d& p) const;

  std::vector<Eigen::Vector2d> path_;
  std::vector<double> cumulative_;  // path length up to each point
  std::vector<double> corner_;      // corner speed at each inner point (cruise at the ends)
  double cruise_ = 0.0;
  FollowerParams params_;
  std::size_t segment_ = 0;
  double s_ = 0.0;
};

}  // namespace hmr::world
