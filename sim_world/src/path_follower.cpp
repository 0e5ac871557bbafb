#include "hmr/world/path_follower.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <utility>

namespace hmr::world {

double corner_speed(double turn, double length, double cruise_mps, double lateral_accel_mps2) {
  turn = std::abs(turn);
  if (turn < 0.3) return cruise_mps;
  const double curvature = turn / std::max(length, 1e-3);
  return std::min(cruise_mps, std::sqrt(lateral_accel_mps2 / curvature));
}

PathFollower::PathFollower(std::vector<Eigen::Vector2d> path, double cruise_mps, const FollowerParams& params)
    : path_(std::move(path)), cruise_(cruise_mps), params_(params) {
  if (path_.empty()) throw std::invalid_argument("path follower: empty path");
  // Repeated points would make zero-length segments without a direction.
  path_.erase(std::unique(path_.begin(), path_.end()), path_.end());
  cumulative_.assign(path_.size(), 0.0);
  for (std::size_t i = 1; i < path_.size(); ++i) cumulative_[i] = cumulative_[i - 1] + (path_[i] - path_[i - 1]).norm();
  std::vector<double> turn(path_.size(), 0.0);
  for (std::size_t i = 1; i + 1 < path_.size(); ++i) {
    const Eigen::Vector2d a = (path_[i] - path_[i - 1]).normalized();
    const Eigen::Vector2d b = (path_[i + 1] - path_[i]).normalized();
    turn[i] = std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b));
  }
  // Pure pursuit rounds a corner over about its look-ahead, so the curvature driven at a vertex is
  // the turning within that window: a corner resampled into several small turns (right lanes)
  // is as tight as the one it came from.
  const double window = params_.lookahead_max_m;
  std::vector<double> turned(path_.size() + 1, 0.0);  // turned[k]: the turning at vertices before k
  for (std::size_t j = 0; j < path_.size(); ++j) turned[j + 1] = turned[j] + turn[j];
  corner_.assign(path_.size(), cruise_);
  for (std::size_t i = 1; i + 1 < path_.size(); ++i) {
    // The vertices within half the window either side (cumulative_ is sorted).
    const auto first = std::lower_bound(cumulative_.begin(), cumulative_.end(), cumulative_[i] - 0.5 * window);
    const auto last = std::upper_bound(cumulative_.begin(), cumulative_.end(), cumulative_[i] + 0.5 * window);
    const double turning = turned[static_cast<std::size_t>(last - cumulative_.begin())] -
                           turned[static_cast<std::size_t>(first - cumulative_.begin())];
    corner_[i] = corner_speed(turning, window, cruise_, params_.lateral_accel_mps2);
  }
}

std::size_t PathFollower::segment_at(double s) const {
  const auto it = std::upper_bound(cumulative_.begin(), cumulative_.end(), s);
  const std::size_t k = static_cast<std::size_t>(std::max<std::ptrdiff_t>(1, it - cumulative_.begin())) - 1;
  return std::min(k, path_.size() - 2);
}

Eigen::Vector2d PathFollower::point_at(double s) const {
  if (s >= length()) return path_.back();
  const std::size_t k = segment_at(s);
  const double len = cumulative_[k + 1] - cumulative_[k];
  return path_[k] + (path_[k + 1] - path_[k]) * ((s - cumulative_[k]) / len);
}

std::pair<double, double> PathFollower::project(std::size_t k, const Eigen::Vector2d& p) const {
  const Eigen::Vector2d ab = path_[k + 1] - path_[k];
  const double t = std::clamp((p - path_[k]).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return {t, (path_[k] + t * ab - p).norm()};
}

PathFollower::Guidance PathFollower::guide(const Eigen::Vector2d& position, double speed) {
  Guidance g;
  const Eigen::Vector2d& goal = path_.back();
  double off = (goal - position).norm();
  if (path_.size() > 1) {
    // Move on to the next segment once past this one's end, or once nearer to the next (the
    // robot cuts corners); only neighbours are compared, so a path folding back near itself
    // cannot make the projection jump ahead.
    auto [t, d] = project(segment_, position);
    while (segment_ + 2 < path_.size()) {
      const auto [t_next, d_next] = project(segment_ + 1, position);
      if (t < 1.0 && d_next >= d) break;
      ++segment_;
      t = t_next;
      d = d_next;
    }
    s_ = std::max(s_, cumulative_[segment_] + t * (cumulative_[segment_ + 1] - cumulative_[segment_]));
    off = d;
  }
  g.off_path_m = off;
  g.remaining_m = length() - s_;
  const double to_goal = (goal - position).norm();
  g.target = goal;
  if (to_goal <= params_.arrival_tolerance_m) {
    g.at_goal = true;
    return g;
  }
  const double lookahead = std::clamp(params_.lookahead_min_m + params_.lookahead_per_speed_s * speed,
                                      params_.lookahead_min_m, params_.lookahead_max_m);
  g.target = point_at(s_ + lookahead);
  // Speed: cruise, limited by what lets the robot brake comfortably to each corner's speed and
  // to a stop at the goal, and in the last metres proportional to the distance left.
  const double a2 = 2.0 * params_.comfort_decel_mps2;
  double v = cruise_;
  for (std::size_t i = segment_ + 1; i + 1 < path_.size(); ++i) {
    const double ahead = cumulative_[i] - s_;
    if (ahead * a2 > cruise_ * cruise_) break;  // far enough not to matter yet
    v = std::min(v, std::sqrt(corner_[i] * corner_[i] + a2 * std::max(0.0, ahead)));
  }
  const double left = std::max(g.remaining_m, to_goal);
  v = std::min({v, std::sqrt(a2 * left), params_.goal_gain_per_s * to_goal + 0.5 * params_.arrival_tolerance_m});
  const Eigen::Vector2d to_target = g.target - position;
  const double dist = to_target.norm();
  if (dist > 1e-9) g.velocity = to_target * (v / dist);
  return g;
}

std::vector<Eigen::Vector2d> PathFollower::ahead() const {
  std::vector<Eigen::Vector2d> out{point_at(s_)};
  for (std::size_t k = segment_ + 1; k < path_.size(); ++k)
    if ((path_[k] - out.back()).norm() > 1e-9) out.push_back(path_[k]);
  return out;
}

PathFollower::Nearest PathFollower::nearest_ahead(const Eigen::Vector2d& p, double horizon) const {
  Nearest n;
  n.point = path_.back();
  n.distance = (p - n.point).norm();
  if (path_.size() > 1) n.direction = (path_.back() - path_[path_.size() - 2]).normalized();
  const double end = s_ + horizon;
  for (std::size_t k = segment_; k + 1 < path_.size() && cumulative_[k] < end; ++k) {
    const Eigen::Vector2d a = k == segment_ ? point_at(s_) : path_[k];
    const Eigen::Vector2d b = cumulative_[k + 1] > end ? point_at(end) : path_[k + 1];
    const Eigen::Vector2d ab = b - a;
    const double len_sq = ab.squaredNorm();
    if (len_sq < 1e-18) continue;
    const double t = std::clamp((p - a).dot(ab) / len_sq, 0.0, 1.0);
    const Eigen::Vector2d q = a + t * ab;
    const double d = (p - q).norm();
    if (d < n.distance) {
      n.point = q;
      n.direction = ab / std::sqrt(len_sq);
      n.distance = d;
    }
  }
  return n;
}

}  // namespace hmr::world
