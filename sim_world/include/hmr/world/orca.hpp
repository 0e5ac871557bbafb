// Optimal Reciprocal Collision Avoidance (van den Berg, Guy, Lin, Manocha: "Reciprocal n-body
// collision avoidance", ISRR 2011): each robot's velocity constraints as half-planes, and the
// 2-D linear program that picks the permitted velocity closest to the preferred one, with the
// 3-D program as fallback when the half-planes leave nothing (it then minimises the largest
// violation of the soft constraints while keeping the hard ones).
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>

namespace hmr::world::orca {

// The velocities v with det(direction, v − point) ≥ 0, i.e. on the left of `direction`
// through `point`. `direction` is a unit vector.
struct Line {
  Eigen::Vector2d point = Eigen::Vector2d::Zero();
  Eigen::Vector2d direction = Eigen::Vector2d::UnitX();
};

inline double det(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }
// How far v lies outside the half-plane (≤ 0 inside).
inline double violation(const Line& line, const Eigen::Vector2d& v) { return det(line.direction, line.point - v); }

// The ORCA half-plane of robot A with respect to robot B: A's share `responsibility` (½ for
// reciprocal avoidance; the shares of A and B add up to 1) of the smallest change of relative
// velocity that avoids collision within `time_horizon`. Bodies already overlapping are pushed apart
// within one `time_step`.
Line agent_line(const Eigen::Vector2d& position, const Eigen::Vector2d& velocity, const Eigen::Vector2d& other_position,
                const Eigen::Vector2d& other_velocity, double combined_radius, double time_horizon, double time_step,
                double responsibility = 0.5);

// The half-plane keeping a disc of `radius` at `position` away from a static convex obstacle whose
// closest point is `closest`, for `time_horizon`: the approach speed towards that point may not
// exceed (distance − radius) / time_horizon, so the disc stays on the far side of the obstacle's
// supporting line through `closest`. A disc already within `radius` may only move away or along.
// Zero velocity always satisfies it.
Line obstacle_line(const Eigen::Vector2d& position, const Eigen::Vector2d& closest, double radius, double time_horizon);

// Optimises on line `line_no` of `lines` within the disc of `radius`, subject to lines before it:
// the point closest to `optimum`, or furthest along the unit `optimum` when `optimize_direction`.
// False (result untouched) when that is infeasible.
bool linear_program1(const std::vector<Line>& lines, std::size_t line_no, double radius,
                     const Eigen::Vector2d& optimum, bool optimize_direction, Eigen::Vector2d& result);
// The velocity in the disc satisfying every line, closest to `optimum` (or furthest along it).
// Returns lines.size() on success, else the index of the line that failed (result is then the
// optimum of the lines before it).
std::size_t linear_program2(const std::vector<Line>& lines, double radius, const Eigen::Vector2d& optimum,
                            bool optimize_direction, Eigen::Vector2d& result);
// Fallback from linear_program2's failure at `begin`: keeps lines [0, hard) satisfied and
// minimises the largest distance by which any other line is violated. `result` is the start
// point and the answer. The hard lines must admit a point of the disc.
void linear_program3(const std::vector<Line>& lines, std::size_t hard, std::size_t begin, double radius,
                     Eigen::Vector2d& result);

struct Solution {
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();
  bool feasible = true;  // every line satisfied; false when the 3-D fallback ran
};
// ORCA's new velocity: lines [0, hard) are hard (walls, the robot's own motion limits), the rest
// soft (other robots). Within the disc of `max_speed`, closest to `preferred`.
Solution solve(const std::vector<Line>& lines, std::size_t hard, double max_speed, const Eigen::Vector2d& preferred);

}  // namespace hmr::world::orca
