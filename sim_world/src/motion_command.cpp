#include "hmr/world/motion_command.hpp"

namespace hmr::world {

std::optional<RecordedCommand> from_motion_command(const msg::MotionCommand& c, Millis time, const Fleet& fleet) {
  const auto id = RobotId::parse(c.robot);
  if (!id || !fleet.contains(*id)) return std::nullopt;
  RecordedCommand command{time, *id, CommandKind::hold, c.command_id, {}, c.max_speed_mps, c.load_kg, std::nullopt};
  for (const auto& w : c.path) command.path.emplace_back(w.x, w.y);
  switch (c.goal) {
    case msg::MotionGoal::HOLD: break;
    case msg::MotionGoal::FOLLOW:
      command.kind = CommandKind::follow;
      command.urgent = c.urgent;
      break;
    case msg::MotionGoal::CHARGE:
      command.kind = CommandKind::charge;
      if (c.charge_ms > 0) command.charge_ms = c.charge_ms;
      break;
  }
  return command;
}

}  // namespace hmr::world
