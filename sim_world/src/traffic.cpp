#include "hmr/world/traffic.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "geometry.hpp"
#include "hmr/world/orca.hpp"

namespace hmr::world {

Eigen::Vector2d follow_traffic(const Robot& r, const std::vector<Robot>& robots, const WorldParams& params) {
  const double speed = r.preferred.norm();
  if (speed <= 0.0) return r.preferred;
  const Eigen::Vector2d dir = r.preferred / speed;
  const double lane = 2.0 * effective_radius(params);
  double cap = speed;
  for (const Robot& o : robots) {
    if (&o == &r || !o.driving || o.yield_to >= 0) continue;  // only behind traffic on its way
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
  if (r.preferred.norm() < 0.05) return r.preferred;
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
