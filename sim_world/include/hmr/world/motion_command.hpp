// An agent's motion command (hmr::msg::MotionCommand, docs/protocol.md) as the world's command.
#pragma once

#include <optional>

#include "hmr/fleet.hpp"
#include "hmr/msg/messages.hpp"
#include "hmr/time.hpp"
#include "hmr/world/recording.hpp"

namespace hmr::world {

// The command to apply at world time `time`; none when it names no robot of `fleet`. A CHARGE
// without a duration (charge_ms 0) charges for the fleet's charging time.
std::optional<RecordedCommand> from_motion_command(const msg::MotionCommand& command, Millis time, const Fleet& fleet);

}  // namespace hmr::world
