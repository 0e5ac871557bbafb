#include "hmr/world/stall_watch.hpp"

#include "hmr/world/recording.hpp"

namespace hmr::world {

void StallWatch::check(const World& world) {
  for (const auto& s : world.states()) {
    Progress& p = progress_[s.id];
    const bool active = !s.done && !s.charging && !s.waiting_for_slot && s.command != CommandKind::hold;
    if (!active || p.command != s.command_id || s.remaining_m < p.best_m - 0.5) {
      p = {s.command_id, s.remaining_m, world.time(), p.command == s.command_id && p.reported};
      continue;
    }
    if (p.reported || world.time() - p.since < after_) continue;
    p.reported = true;
    ++stalls_;
    report(world, s, p);
  }
}

void StallWatch::report(const World& world, const RobotState& s, const Progress& p) {
  std::fprintf(log_, "sim_world: t=%.1f s %s has not got closer to its goal for %.0f s: command %llu (%s, %.1f m left)%s at (%.2f, %.2f); within 2 m:",
               static_cast<double>(world.time()) / 1000.0, s.id.str().c_str(), static_cast<double>(world.time() - p.since) / 1000.0,
               static_cast<unsigned long long>(s.command_id), to_string(s.command), s.remaining_m,
               s.giving_way ? (" giving way to " + s.giving_way_to.str()).c_str() : "", s.pose.position.x(), s.pose.position.y());
  for (const auto& o : world.states()) {
    if (o.id == s.id || (o.pose.position - s.pose.position).norm() > 2.0) continue;
    std::fprintf(log_, " %s (%.2f, %.2f, %s%s%s)", o.id.str().c_str(), o.pose.position.x(), o.pose.position.y(),
                 o.done ? "done " : "", to_string(o.command),
                 o.charging ? ", charging" : o.waiting_for_slot ? ", waiting for a slot" : o.stuck ? ", stuck" : "");
  }
  std::fprintf(log_, "\n");
}

}  // namespace hmr::world
