#include "hmr/world/replay.hpp"

#include <filesystem>

#include "hmr/map.hpp"
#include "hmr/world/stall_watch.hpp"

namespace hmr::world {
namespace {

void log_state(std::FILE* log, Millis time, const RobotState& s) {
  std::fprintf(log, "  t=%.1f %s at (%.2f, %.2f) yaw %.2f v %.2f, %.0f J, command %llu %s%s, %.1f m left%s%s%s, wants (%.2f, %.2f), goes (%.2f, %.2f)\n",
               static_cast<double>(time) / 1000.0, s.id.str().c_str(), s.pose.position.x(), s.pose.position.y(), s.pose.yaw,
               s.speed_mps, s.energy_j, static_cast<unsigned long long>(s.command_id), to_string(s.command), s.done ? " done" : "",
               s.remaining_m, s.stuck ? ", stuck" : "", s.waiting_for_slot ? ", waiting for a slot" : "",
               s.giving_way ? (", giving way to " + s.giving_way_to.str()).c_str() : "", s.preferred_velocity.x(),
               s.preferred_velocity.y(), s.avoiding_velocity.x(), s.avoiding_velocity.y());
}

}  // namespace

ReplayOutcome replay(const Recording& rec, const std::string& file, const ReplayOptions& options, std::FILE* log) {
  // Relative paths in the header are relative to the recording (a run folder moved, a test's data).
  const auto beside_recording = [&](const std::string& path) {
    const std::filesystem::path p(path);
    return p.is_absolute() ? p : std::filesystem::path(file).parent_path() / p;
  };
  const Fleet fleet = Fleet::load(beside_recording(rec.header.fleet_file));
  WorldParams params;
  params.step_ms = rec.header.step_ms;
  if (!rec.header.overtaking) params.pass_offset_m = 0.0;
  World sim(Map::load(beside_recording(rec.header.map_file)), fleet.energy, params);
  add_fleet(sim, fleet, rec.header.robots_per_class);
  const Millis end = (rec.commands.empty() ? 0 : rec.commands.back().time) + static_cast<Millis>(options.extra_s * 1000.0);
  std::fprintf(log, "sim_world: replaying %zu commands to %s for %zu robots until t=%.1f s\n", rec.commands.size(),
               file.c_str(), sim.size(), static_cast<double>(end) / 1000.0);
  StallWatch stalls(options.stall_after, log);
  std::size_t next = 0;
  while (sim.time() <= end) {
    for (; next < rec.commands.size() && rec.commands[next].time <= sim.time(); ++next) {
      try {
        apply(sim, rec.commands[next]);
      } catch (const std::exception& e) {
        std::fprintf(log, "sim_world: command for %s refused: %s\n", rec.commands[next].robot.str().c_str(), e.what());
      }
    }
    sim.step();
    stalls.check(sim);
    if (!options.watch.empty() && sim.time() % 1000 == 0)
      for (const auto& s : sim.states())
        if (options.watch == "all" || s.id.str() == options.watch) log_state(log, sim.time(), s);
  }
  ReplayOutcome outcome{sim.time(), stalls.stalls(), 0, sim.stats().emergency_stops};
  for (const auto& s : sim.states()) outcome.unfinished += s.done ? 0 : 1;
  std::fprintf(log, "sim_world: replay over at t=%.1f s: %llu stalls, %zu commands unfinished, %llu emergency stops\n",
               static_cast<double>(outcome.end) / 1000.0, static_cast<unsigned long long>(outcome.stalls), outcome.unfinished,
               static_cast<unsigned long long>(outcome.emergency_stops));
  return outcome;
}

}  // namespace hmr::world
