#include "hmr/world/traffic.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "geometry.hpp"
#include "hmr/world/orca.hpp"

namespace hmr::world {

namespace {

// Where a robot is on its path: the path's direction there (along), and a frame to measure the
// others in: how far ahead along it, and how far left of the path.
struct PathFrame {
  Eigen::Vector2d at, point, along;
  double ahead(const Eigen::Vector2d& q) const { return (q - at).dot(along); }
  double left(const Eigen::Vector2d& q) const { return orca::det(along, q - point); }
};

PathFrame path_frame(const Robot& r) {
  const Eigen::Vector2d p = r.body.position();
  const PathFollower::Nearest n = r.follower.nearest_ahead(p, 1.0);
  return {p, n.point, n.direction};
}

// The robot in r's lane ahead that holds it back most (as follow_traffic finds them), or -1.
int slowest_ahead(const Robot& r, const std::vector<Robot>& robots, const Eigen::Vector2d& dir, const WorldParams& params) {
  const double lane = 2.0 * effective_radius(params);
  int slowest = -1;
  double slowest_along = 0.0;
  for (std::size_t k = 0; k < robots.size(); ++k) {
    const Robot& o = robots[k];
    if (&o == &r || !o.driving || o.yield_to >= 0) continue;
    const Eigen::Vector2d rel = o.body.position() - r.body.position();
    const double ahead = rel.dot(dir);
    if (ahead <= 0.0 || ahead > params.follow_range_m || std::abs(orca::det(dir, rel)) >= lane) continue;
    const double along = o.body.velocity().dot(dir);
    if (along < params.follow_min_speed_mps) continue;
    if (slowest < 0 || along < slowest_along) {
      slowest = static_cast<int>(k);
      slowest_along = along;
    }
  }
  return slowest;
}

}  // namespace

int overtaking(std::size_t index, const std::vector<Robot>& robots, const Walls& walls, const WorldParams& params) {
  const Robot& r = robots[index];
  const double speed = r.preferred.norm();
  if (params.pass_offset_m <= 0.0 || !r.driving || r.stuck || r.returning || r.yield_to >= 0 || speed <= 0.0)
    return -1;
  const PathFrame frame = path_frame(r);
  const double r_eff = effective_radius(params);
  const double lane = 2.0 * r_eff;
  const bool going_on = r.passing >= 0;
  const int slower = going_on ? r.passing : slowest_ahead(r, robots, r.preferred / speed, params);
  if (slower < 0) return -1;
  const Robot& o = robots[static_cast<std::size_t>(slower)];
  if (!o.driving || o.yield_to >= 0) return -1;
  const double o_ahead = frame.ahead(o.body.position());
  if (o_ahead < -(lane + params.pass_merge_gap_m)) return -1;  // passed: merge back
  const double o_speed = std::max(0.0, o.body.velocity().dot(frame.along));
  if (!going_on && o_speed > speed - params.pass_min_gain_mps) return -1;
  const bool beside = o_ahead < 0.5 * lane;  // committed: cutting back in now would be worse

  // The pass: from here until `pass_merge_gap_m` ahead of the slower robot, gaining on it at the
  // difference of the speeds; meanwhile an oncoming robot may cover as much at the top speed.
  const double gain = std::max(speed - o_speed, 0.1);
  const double to_gain = o_ahead + lane + params.pass_merge_gap_m;
  const double pass_s = to_gain / gain;
  const double pass_m = speed * pass_s;
  if (!going_on && r.guidance.remaining_m < pass_m + params.pass_min_left_m) return -1;
  double top_speed = 0.0;
  for (const Robot& k : robots) top_speed = std::max(top_speed, k.class_speed);
  const double clear_m = pass_m + top_speed * pass_s + params.pass_margin_m;
  const double line = frame.left(o.body.position()) + params.pass_offset_m;

  for (double s = 0.0; s <= pass_m; s += 0.5) {
    const Eigen::Vector2d q = frame.point + frame.along * s + Eigen::Vector2d(-frame.along.y(), frame.along.x()) * line;
    if (walls.clearance(q, params.pass_wall_clearance_m) < params.pass_wall_clearance_m) return beside ? slower : -1;
  }
  for (std::size_t k = 0; k < robots.size(); ++k) {
    if (k == index || static_cast<int>(k) == slower) continue;
    const Eigen::Vector2d q = robots[k].body.position();
    const double ahead = frame.ahead(q);
    if (ahead > -1.0 && ahead < clear_m && std::abs(frame.left(q) - line) < lane + 0.1) return beside ? slower : -1;
  }
  return slower;
}

Eigen::Vector2d passing_velocity(const Robot& r, const Robot& slower, const WorldParams& params) {
  const double speed = r.preferred.norm();
  const PathFrame frame = path_frame(r);
  const double line = frame.left(slower.body.position()) + params.pass_offset_m;
  const double lateral = std::clamp(params.pass_lateral_gain_per_s * (line - frame.left(frame.at)), -0.5 * speed,
                                    0.5 * speed);
  const Eigen::Vector2d left(-frame.along.y(), frame.along.x());
  return normalized_or_zero(frame.along * speed + left * lateral) * speed;
}

Eigen::Vector2d follow_traffic(const Robot& r, const std::vector<Robot>& robots, const WorldParams& params) {
  const double speed = r.preferred.norm();
  if (speed <= 0.0) return r.preferred;
  const Eigen::Vector2d dir = r.preferred / speed;
  const double lane = 2.0 * effective_radius(params);
  double cap = speed;
  for (std::size_t k = 0; k < robots.size(); ++k) {
    const Robot& o = robots[k];
    if (&o == &r || !o.driving || o.yield_to >= 0) continue;  // only behind traffic on its way
    if (static_cast<int>(k) == r.passing) continue;
    const Eigen::Vector2d rel = o.body.position() - r.body.position();
    const double ahead = rel.dot(dir);
    if (ahead <= 0.0 || ahead > params.follow_range_m || std::abs(orca::det(dir, rel)) >= lane) continue;
    const double along = o.body.velocity().dot(dir);
    if (along < params.follow_min_speed_mps) continue;  // queues and jams: avoidance and the deadlock rules
    const double gap = ahead - lane;
    cap = std::min(cap, std::max(0.0, along + params.follow_gain_per_s * (gap - params.follow_gap_m)));
  }
  return dir * cap;
}

Eigen::Vector2d keep_right(const Robot& r, const std::vector<Robot>& robots, const WorldParams& params) {
  const Eigen::Vector2d dir = normalized_or_zero(r.preferred);
  if (r.preferred.norm() < 0.05 || r.passing >= 0) return r.preferred;  // a pass checked its way was clear
  const double r_eff = effective_radius(params);
  const double lane = 2.0 * r_eff + 0.2;
  double turn = 0.0;
  for (const Robot& o : robots) {
    if (&o == &r) continue;
    const Eigen::Vector2d rel = o.body.position() - r.body.position();
    const double dist = rel.norm();
    const double ahead = rel.dot(dir);
    const double lateral = orca::det(dir, rel);  // > 0: on the left
    if (dist >= params.keep_right_range_m || ahead <= 0.0 || lateral > lane || lateral < -r_eff) continue;
    const bool oncoming = o.body.velocity().dot(dir) < -0.05 || (o.driving && o.preferred.dot(dir) < -0.05);
    if (!oncoming) continue;
    turn = std::max(turn, params.keep_right_rad * (1.0 - dist / params.keep_right_range_m));
  }
  if (turn > 0.0) return Eigen::Rotation2Dd(-turn) * r.preferred;
  return r.preferred;
}

Eigen::Vector2d make_way(const Robot& leader, const Robot& o, const Walls& walls, const WorldParams& params) {
  const double r_eff = effective_radius(params);
  const double clear = 2.0 * r_eff + 0.1;  // this far off a path is out of its way
  const Eigen::Vector2d p = o.body.position();
  const PathFollower::Nearest n = leader.follower.nearest_ahead(p, params.yield_horizon_m);
  if (n.distance >= clear) return Eigen::Vector2d::Zero();
  // To the side it is already on (the right when on the path), else the other side, else
  // straight along: the first of these with floor to go to.
  const double lateral = orca::det(n.direction, p - n.point);
  const double side = lateral > 0.05 ? 1.0 : -1.0;
  const Eigen::Vector2d aside(-side * n.direction.y(), side * n.direction.x());
  const Eigen::Vector2d options[] = {normalized_or_zero(aside + 0.7 * n.direction),
                                     normalized_or_zero(-aside + 0.7 * n.direction), n.direction};
  for (const Eigen::Vector2d& way : options)
    if (walls.clearance(p + 0.5 * way, r_eff) >= r_eff) return way;
  return options[0];
}

Eigen::Vector2d give_way(const Robot& o, const Robot& leader, const Walls& walls, const WorldParams& params) {
  // Out of the leader's way, a robot goes about its business but does not step back into it. The
  // leader ignores the robots giving way to it (World::avoid()), so it presses on while they move;
  // the final check keeps the bodies apart.
  const Eigen::Vector2d way = make_way(leader, o, walls, params);
  if (!way.isZero()) return way * std::min(params.yield_speed_mps, o.class_speed);
  const PathFollower::Nearest n = leader.follower.nearest_ahead(o.body.position(), params.yield_horizon_m);
  const Eigen::Vector2d towards = normalized_or_zero(n.point - o.body.position());
  Eigen::Vector2d preferred = o.preferred;
  const double into = preferred.dot(towards);
  if (into > 0.0) preferred -= into * towards;
  return preferred;
}

}  // namespace hmr::world
