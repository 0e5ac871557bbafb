#include "hmr/world/deadlocks.hpp"

#include <algorithm>

#include "geometry.hpp"
#include "hmr/world/traffic.hpp"

namespace hmr::world {
namespace {

Eigen::Vector2d heading_of(const Robot& r) {
  Eigen::Vector2d d = normalized_or_zero(r.preferred);
  if (d.isZero()) d = normalized_or_zero(r.guidance.target - r.body.position());
  return d;
}

void stop_giving_way(Robot& o, Millis time) {
  o.yield_to = -1;
  if (o.driving) {
    o.best_remaining = o.guidance.remaining_m;  // a fresh start: it does not claim the way back at once
    o.last_progress = time;
  }
  if (o.waiting && !o.parked) o.station = o.body.position();  // waiting for a slot: no place to go back to
}

// One step's resolution.
class Resolution {
 public:
  Resolution(std::vector<Robot>& robots, Millis time, const Walls& walls, const WorldParams& params, WorldStats& stats)
      : robots_(robots), time_(time), walls_(walls), params_(params), stats_(stats),
        contact_(2.0 * effective_radius(params) + params.blocking_gap_m),
        jammed_(robots.size(), 0), demoted_(robots.size(), 0) {}

  // A give-way ends after its time, when the robot given way to no longer drives or gives way
  // itself, or once it has gone past.
  void end_give_ways() {
    const double horizon = params_.yield_horizon_m;
    for (Robot& o : robots_) {
      if (o.yield_to < 0) continue;
      const Robot& leader = robots_[static_cast<std::size_t>(o.yield_to)];
      const Eigen::Vector2d rel = o.body.position() - leader.body.position();
      const bool over = time_ >= o.yield_until || !leader.driving || leader.yield_to >= 0 ||
                        rel.dot(heading_of(leader)) < -effective_radius(params_) || rel.norm() > horizon + contact_;
      if (over) stop_giving_way(o, time_);
    }
  }

  // Robot i, in priority order: if it is stuck and leads its jam, the robots in its way give way.
  void consider(std::size_t i) {
    if (!takes_the_lead(i)) return;
    const Eigen::Vector2d dir = heading_of(robots_[i]);
    if (dir.isZero()) return;
    gather_jam(i);
    clear_the_way(i, dir);
  }

  // Whoever was making way for a stuck robot in the jam of a leader before it goes back to its own
  // business.
  void release_demoted() {
    for (Robot& o : robots_)
      if (o.yield_to >= 0 && demoted_[static_cast<std::size_t>(o.yield_to)]) stop_giving_way(o, time_);
  }

 private:
  bool takes_the_lead(std::size_t i) {
    Robot& r = robots_[i];
    r.stuck = r.driving && time_ - r.last_progress >= seconds_to_millis(params_.stuck_after_s);
    const bool leads = r.stuck && r.yield_to < 0 && !jammed_[i] && time_ >= r.humble_until;
    if (!leads) r.leading_since = -1;
    if (!r.stuck || r.yield_to >= 0) return false;
    if (jammed_[i]) {
      demoted_[i] = 1;
      return false;
    }
    if (time_ < r.humble_until) return false;
    // A leader still stuck after leading for long cannot be helped this way (those in its way are
    // wedged in a corner, say): it stands back for a while, and may be made to give way itself,
    // so that another robot of the jam leads.
    if (r.leading_since < 0) r.leading_since = time_;
    if (time_ - r.leading_since >= seconds_to_millis(params_.lead_timeout_s)) {
      r.leading_since = -1;
      r.humble_until = time_ + seconds_to_millis(params_.stand_back_s);
      return false;
    }
    return true;
  }

  // The robots in contact with leader i, transitively, within `jam_radius_m`: nobody else leads them.
  void gather_jam(std::size_t i) {
    const Robot& r = robots_[i];
    jam_.assign(1, i);
    jammed_[i] = 1;
    for (std::size_t c = 0; c < jam_.size(); ++c) {
      const Eigen::Vector2d from = robots_[jam_[c]].body.position();
      for (std::size_t j = 0; j < robots_.size(); ++j) {
        const Eigen::Vector2d q = robots_[j].body.position();
        if (jammed_[j] || (q - from).norm() >= contact_ || (q - r.body.position()).norm() > params_.jam_radius_m) continue;
        jammed_[j] = 1;
        jam_.push_back(j);
      }
    }
  }

  // Those in contact ahead of leader i give way, and, transitively, those in contact ahead of a
  // robot making way, in the direction it makes way.
  void clear_the_way(std::size_t i, const Eigen::Vector2d& dir) {
    const Robot& r = robots_[i];
    chain_.clear();
    push_.clear();
    for (std::size_t j = 0; j < robots_.size(); ++j) claim(i, j, r.body.position(), dir);
    // Nobody ahead, yet stuck: wedged between a wall and robots beside it (a robot parked in a
    // door, next to a door post, for minutes). Those in contact that stand still make way too.
    if (chain_.empty())
      for (std::size_t j = 0; j < robots_.size(); ++j)
        if (!robots_[j].driving) claim(i, j, r.body.position(), Eigen::Vector2d::Zero());
    for (std::size_t c = 0; c < chain_.size(); ++c)
      for (std::size_t j = 0; j < robots_.size(); ++j) claim(i, j, robots_[chain_[c]].body.position(), push_[c]);
  }

  // Robot j gives way to leader i if it is in contact with `from` (ahead of it, along `towards`
  // unless zero) and in the leader's way, and may be made to.
  void claim(std::size_t i, std::size_t j, const Eigen::Vector2d& from, const Eigen::Vector2d& towards) {
    const Robot& r = robots_[i];
    Robot& o = robots_[j];
    if (j == i || o.anchored || (o.driving && !outranks(r, o) && time_ >= o.humble_until)) return;
    // Already making way for a robot of higher priority (or for this one): leave it be.
    if (o.yield_to >= 0 && !outranks(r, robots_[static_cast<std::size_t>(o.yield_to)])) return;
    const Eigen::Vector2d rel = o.body.position() - from;
    if (rel.norm() >= contact_ || (!towards.isZero() && rel.dot(towards) <= 0.0)) return;
    const Eigen::Vector2d way = make_way(r, o, walls_, params_);
    if (way.isZero()) return;  // beside the path: not in the way
    o.yield_to = static_cast<int>(i);
    o.yield_until = time_ + seconds_to_millis(params_.yield_s);
    ++stats_.give_ways;
    chain_.push_back(j);
    push_.push_back(way);
  }

  std::vector<Robot>& robots_;
  const Millis time_;
  const Walls& walls_;
  const WorldParams& params_;
  WorldStats& stats_;
  const double contact_;  // robots closer than this press on each other
  std::vector<char> jammed_;   // per robot: in the jam of a leader already
  std::vector<char> demoted_;  // per robot: stuck in such a jam, leading nobody
  std::vector<std::size_t> jam_, chain_;  // a leader's jam; the robots giving way to it, in order
  std::vector<Eigen::Vector2d> push_;     // and where each makes way to
};

}  // namespace

bool outranks(const Robot& a, const Robot& b) {
  if (a.driving != b.driving) return a.driving;
  if (a.driving && a.urgent != b.urgent) return a.urgent;
  return a.leg_start != b.leg_start ? a.leg_start < b.leg_start : a.id < b.id;
}

void DeadlockResolver::resolve(std::vector<Robot>& robots, Millis time, const Walls& walls, const WorldParams& params,
                               WorldStats& stats) {
  Resolution resolution(robots, time, walls, params, stats);
  resolution.end_give_ways();
  // In priority order (outranks()), a stuck robot makes the robots in its way give way: those in
  // contact ahead of it, and, transitively, those in contact ahead of a robot making way, in the
  // direction it makes way. Only robots not driving, and driving ones of lower priority, are made
  // to, taking them over from any leader of lower priority; a robot giving way leads nobody. So
  // among robots blocking each other the first in priority goes first, and the others make room
  // in front of it.
  //
  // One leader per jam: a stuck robot in the jam of a leader of higher priority (the robots in
  // contact with that leader, transitively, within `jam_radius_m`) leads nobody, and whoever was
  // making way for it goes back to its own business. Two leaders would push the same robots in
  // different directions.
  std::stable_sort(priority_order_.begin(), priority_order_.end(),
                   [&](std::size_t a, std::size_t b) { return outranks(robots[a], robots[b]); });
  for (std::size_t i : priority_order_) resolution.consider(i);
  resolution.release_demoted();
}

}  // namespace hmr::world
