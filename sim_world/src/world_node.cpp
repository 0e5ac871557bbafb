#include "hmr/world/world_node.hpp"

#include <algorithm>
#include <cstdio>

#include "hmr/dds/topics.hpp"
#include "hmr/msg/checks.hpp"
#include "hmr/process/service_manager.hpp"
#include "hmr/world/motion_command.hpp"
#include "hmr/world/recording.hpp"
#include "hmr/world/snapshot.hpp"

namespace hmr::world {

WorldNode::WorldNode(World& world, const Fleet& fleet, const WorldNodeParams& params)
    : world_(world),
      fleet_(fleet),
      params_(params),
      stalls_(params.stall_after, stderr),
      participant_(dds::join_domain(params.domain_id, params.dds_security, "sim_world")),
      // Every robot writes its commands in its body's partition (DDS Security allows no other).
      commands_(dds::make_reader<msg::MotionCommand>(participant_, dds::robot_partition("*"))),
      bodies_([&] {
        std::map<RobotId, dds::Writer<msg::WorldRobot>> bodies;
        for (const auto& s : world.states())
          bodies.emplace(s.id, dds::make_writer<msg::WorldRobot>(participant_, dds::robot_partition(s.id.str())));
        return bodies;
      }()),
      clock_(dds::make_writer<msg::Clock>(participant_)),
      shutdown_(participant_),
      waitset_(participant_) {
  waitset_.attach(commands_);
  shutdown_id_ = waitset_.attach(shutdown_);
}

void WorldNode::run() {
  const Millis step_ms = world_.params().step_ms;
  std::fprintf(stderr, "sim_world: %zu robots, step %llu ms, x%.1f, domain %llu\n", world_.size(),
               static_cast<unsigned long long>(step_ms), params_.real_time_factor,
               static_cast<unsigned long long>(params_.domain_id));
  const auto step_wall = std::chrono::duration<double, std::milli>(static_cast<double>(step_ms) / params_.real_time_factor);
  auto start = Clock::now();
  std::uint64_t steps = 0;  // since `start`
  std::uint64_t dropped_steps = 0;
  // At most this many steps of backlog are caught up at once: a world starved of CPU then runs
  // slower than its factor, smoothly, rather than in bursts the other processes cannot follow.
  constexpr std::uint64_t max_backlog = 4;
  auto last_clock = Clock::now() - std::chrono::hours(1);
  bool clock_published = false;
  for (const auto& s : world_.states()) publish(s);

  while (true) {
    const auto due = start + std::chrono::duration_cast<Clock::duration>(step_wall * static_cast<double>(steps + 1));
    const auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(due - Clock::now());
    const auto ready = waitset_.wait(std::max(wait, std::chrono::milliseconds(0)));
    if (std::find(ready.begin(), ready.end(), shutdown_id_) != ready.end()) break;
    apply_commands();
    if (Clock::now() < due) continue;
    world_.step();
    stalls_.check(world_);
    ++steps;
    const auto now = Clock::now();
    if (now - due > step_wall * static_cast<double>(max_backlog)) {
      const auto behind = static_cast<std::uint64_t>((now - due) / step_wall);
      dropped_steps += behind;
      start = now;
      steps = 0;
    }
    publish_changes(now);
    if (now - last_clock >= params_.clock_interval) {
      clock_.write({world_.time(), params_.real_time_factor});
      last_clock = now;
      if (!params_.state_file.empty()) write_snapshot(params_.state_file.string(), snapshot(world_));
      clock_published = true;
    }
    if (params_.on_beat)
      params_.on_beat({clock_published, world_.time(), world_.size(),
                       static_cast<double>(dropped_steps * static_cast<std::uint64_t>(step_ms)) / 1000.0});
  }
  const auto& stats = world_.stats();
  std::fprintf(stderr,
               "sim_world: stopping after %llu steps (%llu emergency stops, %llu overtakings, %llu give-ways, %llu "
               "waits for a charging slot, %llu stalls); fell behind x%.1f by %.1f s of simulated time\n",
               static_cast<unsigned long long>(stats.steps), static_cast<unsigned long long>(stats.emergency_stops),
               static_cast<unsigned long long>(stats.passes),
               static_cast<unsigned long long>(stats.give_ways), static_cast<unsigned long long>(stats.slot_waits),
               static_cast<unsigned long long>(stalls_.stalls()), params_.real_time_factor,
               static_cast<double>(dropped_steps * static_cast<std::uint64_t>(step_ms)) / 1000.0);
}

void WorldNode::apply_commands() {
  const auto drop = [](const std::string& why) {
    std::fprintf(stderr, "%ssim_world: %s\n", log_prefix(LogPriority::warning), why.c_str());
  };
  for (const msg::MotionCommand& c : msg::plausible(commands_.take(), fleet_, world_.map().distances(), drop)) {
    const std::optional<RecordedCommand> command = from_motion_command(c, world_.time(), fleet_);
    if (!command) continue;
    if (params_.record) *params_.record << to_json_line(*command) << std::endl;  // flushed: a killed world keeps its log
    try {
      apply(world_, *command);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%ssim_world: command for %s refused: %s\n", log_prefix(LogPriority::warning),
                   c.robot.c_str(), e.what());
    }
  }
}

void WorldNode::publish(const RobotState& s) {
  bodies_.at(s.id).write({s.id.str(), world_.time(), s.pose.position.x(), s.pose.position.y(), s.pose.yaw, s.speed_mps,
                          s.energy_j, s.charging, static_cast<std::uint32_t>(s.command_id), s.done});
  reported_[s.id] = {s.command_id, s.done};
  last_report_[s.id] = Clock::now();
}

void WorldNode::publish_changes(Clock::time_point now) {
  for (const auto& s : world_.states()) {
    const auto& [command, done] = reported_[s.id];
    if (command != s.command_id || done != s.done || now - last_report_[s.id] >= params_.publish_interval) publish(s);
  }
}

}  // namespace hmr::world
