#include "hmr/world/orca.hpp"

#include <algorithm>
#include <cmath>

namespace hmr::world::orca {
namespace {

constexpr double kEpsilon = 1e-9;

Eigen::Vector2d perpendicular_right(const Eigen::Vector2d& u) { return {u.y(), -u.x()}; }

}  // namespace

Line agent_line(const Eigen::Vector2d& position, const Eigen::Vector2d& velocity, const Eigen::Vector2d& other_position,
                const Eigen::Vector2d& other_velocity, double combined_radius, double time_horizon, double time_step,
                double responsibility) {
  const Eigen::Vector2d rel_position = other_position - position;
  const Eigen::Vector2d rel_velocity = velocity - other_velocity;
  const double dist_sq = rel_position.squaredNorm();
  const double r = combined_radius;
  const double r_sq = r * r;
  Line line;
  Eigen::Vector2d u;
  if (dist_sq > r_sq) {
    // The velocity obstacle is the cone of the disc of radius r around rel_position / τ, cut off
    // by that disc; w is the relative velocity seen from the cut-off centre.
    const Eigen::Vector2d w = rel_velocity - rel_position / time_horizon;
    const double w_sq = w.squaredNorm();
    const double dot = w.dot(rel_position);
    if (dot < 0.0 && dot * dot > r_sq * w_sq) {
      // Closest boundary point is on the cut-off circle.
      const double w_len = std::sqrt(w_sq);
      const Eigen::Vector2d unit_w = w / w_len;
      line.direction = perpendicular_right(unit_w);
      u = (r / time_horizon - w_len) * unit_w;
    } else {
      // Closest boundary point is on a leg of the cone: the one on w's side of rel_position.
      const double leg = std::sqrt(dist_sq - r_sq);
      if (det(rel_position, w) > 0.0) {
        line.direction = Eigen::Vector2d(rel_position.x() * leg - rel_position.y() * r,
                                         rel_position.x() * r + rel_position.y() * leg) / dist_sq;
      } else {
        line.direction = -Eigen::Vector2d(rel_position.x() * leg + rel_position.y() * r,
                                          -rel_position.x() * r + rel_position.y() * leg) / dist_sq;
      }
      u = rel_velocity.dot(line.direction) * line.direction - rel_velocity;
    }
  } else {
    // Already overlapping: the cut-off disc at 1 / time_step, so the bodies separate in one step.
    Eigen::Vector2d w = rel_velocity - rel_position / time_step;
    double w_len = w.norm();
    if (w_len < kEpsilon) {
      // Degenerate (relative velocity exactly closing the gap): push straight apart, or along x
      // for coincident centres; either way a fixed rule.
      w = dist_sq > kEpsilon ? Eigen::Vector2d(-rel_position / std::sqrt(dist_sq)) : Eigen::Vector2d::UnitX();
      w_len = 0.0;
    }
    const Eigen::Vector2d unit_w = w_len > 0.0 ? Eigen::Vector2d(w / w_len) : w;
    line.direction = perpendicular_right(unit_w);
    u = (r / time_step - w_len) * unit_w;
  }
  line.point = velocity + responsibility * u;
  return line;
}

Line obstacle_line(const Eigen::Vector2d& position, const Eigen::Vector2d& closest, double radius, double time_horizon) {
  const Eigen::Vector2d away = position - closest;
  const double d = away.norm();
  // A centre exactly on the obstacle has no direction to leave by; the caller never gets there
  // (bodies keep their radius from walls), so any fixed normal will do.
  const Eigen::Vector2d n = d > kEpsilon ? Eigen::Vector2d(away / d) : Eigen::Vector2d::UnitX();
  Line line;
  line.point = -std::max(0.0, d - radius) / time_horizon * n;  // n·v ≥ −(d − r)/τ
  line.direction = perpendicular_right(n);                      // n on the left
  return line;
}

bool linear_program1(const std::vector<Line>& lines, std::size_t line_no, double radius,
                     const Eigen::Vector2d& optimum, bool optimize_direction, Eigen::Vector2d& result) {
  const Line& line = lines[line_no];
  const double dot = line.point.dot(line.direction);
  const double discriminant = dot * dot + radius * radius - line.point.squaredNorm();
  if (discriminant < 0.0) return false;  // the line misses the speed disc
  const double root = std::sqrt(discriminant);
  double t_left = -dot - root;
  double t_right = -dot + root;
  for (std::size_t j = 0; j < line_no; ++j) {
    const double denominator = det(line.direction, lines[j].direction);
    const double numerator = det(lines[j].direction, line.point - lines[j].point);
    if (std::abs(denominator) <= kEpsilon) {
      if (numerator < 0.0) return false;  // parallel, and this line lies outside line j
      continue;
    }
    const double t = numerator / denominator;
    if (denominator >= 0.0) {
      t_right = std::min(t_right, t);  // line j bounds this one on the right
    } else {
      t_left = std::max(t_left, t);
    }
    if (t_left > t_right) return false;
  }
  double t;
  if (optimize_direction) {
    t = optimum.dot(line.direction) > 0.0 ? t_right : t_left;
  } else {
    t = std::clamp(line.direction.dot(optimum - line.point), t_left, t_right);
  }
  result = line.point + t * line.direction;
  return true;
}

std::size_t linear_program2(const std::vector<Line>& lines, double radius, const Eigen::Vector2d& optimum,
                            bool optimize_direction, Eigen::Vector2d& result) {
  if (optimize_direction) {
    result = optimum * radius;  // optimum is a unit direction here
  } else if (optimum.squaredNorm() > radius * radius) {
    result = optimum.normalized() * radius;
  } else {
    result = optimum;
  }
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (violation(lines[i], result) > 0.0) {
      // The optimum so far violates line i: the new optimum lies on it.
      const Eigen::Vector2d previous = result;
      if (!linear_program1(lines, i, radius, optimum, optimize_direction, result)) {
        result = previous;
        return i;
      }
    }
  }
  return lines.size();
}

void linear_program3(const std::vector<Line>& lines, std::size_t hard, std::size_t begin, double radius,
                     Eigen::Vector2d& result) {
  double distance = 0.0;  // the largest violation so far
  std::vector<Line> projected;
  for (std::size_t i = begin; i < lines.size(); ++i) {
    if (violation(lines[i], result) <= distance) continue;
    // Line i is violated by more than the current worst: find the point minimising the
    // violation of lines i and j < i together, projected onto the space of line i.
    projected.assign(lines.begin(), lines.begin() + static_cast<std::ptrdiff_t>(hard));
    for (std::size_t j = hard; j < i; ++j) {
      Line line;
      const double determinant = det(lines[i].direction, lines[j].direction);
      if (std::abs(determinant) <= kEpsilon) {
        if (lines[i].direction.dot(lines[j].direction) > 0.0) continue;  // same direction: no bound
        line.point = 0.5 * (lines[i].point + lines[j].point);            // opposite: halfway between
      } else {
        line.point = lines[i].point +
                     (det(lines[j].direction, lines[i].point - lines[j].point) / determinant) * lines[i].direction;
      }
      line.direction = (lines[j].direction - lines[i].direction).normalized();
      projected.push_back(line);
    }
    const Eigen::Vector2d previous = result;
    const Eigen::Vector2d toward_line_i(-lines[i].direction.y(), lines[i].direction.x());
    if (linear_program2(projected, radius, toward_line_i, true, result) < projected.size()) {
      // Cannot fail in exact arithmetic (the result so far is feasible); on rounding keep it.
      result = previous;
    }
    distance = violation(lines[i], result);
  }
}

Solution solve(const std::vector<Line>& lines, std::size_t hard, double max_speed, const Eigen::Vector2d& preferred) {
  Solution s;
  const std::size_t failed = linear_program2(lines, max_speed, preferred, false, s.velocity);
  if (failed < lines.size()) {
    s.feasible = false;
    linear_program3(lines, hard, failed, max_speed, s.velocity);
  }
  return s;
}

}  // namespace hmr::world::orca
