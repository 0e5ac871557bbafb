// robot_agent: one robot of the fleet as its own process. Joins the DDS domain, follows the
// fleet's clock, runs the protocol core (hmr/agent/agent_core.hpp) on what arrives and writes
// what it answers (hmr/agent/agent_node.hpp). Stops cleanly on SIGINT/SIGTERM (its writers are
// unregistered, so the others see it leave at once rather than after the liveliness lease).

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <iostream>
#include <stdexcept>
#include <string>
#include <utility>

#include "hmr/agent/agent_node.hpp"
#include "hmr/process/command_line.hpp"
#include "hmr/process/dds_security_option.hpp"
#include "hmr/process/memory.hpp"
#include "hmr/process/service_manager.hpp"
#include "hmr/process/stop_signals.hpp"
#include "hmr/waiting_places.hpp"

namespace {

struct Options {
  std::string robot, fleet_file = std::string(HMR_DATA_DIR) + "/config/fleet-er-ua.json";
  std::string map_file = std::string(HMR_DATA_DIR) + "/maps/hospital.map";
  std::string capacity = "whole-list", penalty = "total", travel = "learned", idle_wait = "spread";
  std::string monitor = "on", urgent_legs = "on", bound_sum = "quadrature", allocator = "hmr-odta";
  hmr::DdsJoin dds;
  std::uint64_t domain = 0, bid_window = 500, reply_window = 1500, grace = 3000, state_period = 1000;
  bool no_world = false;
  double rtf = 1.0, energy_reserve = 0.1, energy_floor = 0.03, hard_margin = -1, blocked_after = 120, stuck_after = 1800;
  double bound_quantile = hmr::TravelEstimator::Options{}.bound_quantile;
  hmr::RobotId id;  // parsed from `robot`
};

// Exits on --help and on malformed options.
Options parse_options(int argc, char** argv) {
  Options o;
  hmr::CommandLine cli("robot_agent",
                       "One robot of the fleet: runs and joins auctions over DDS (HMR-ODTA algorithms 1-4),\n"
                       "schedules what it wins with the STN and drives it (algorithm 5). Stops cleanly on SIGTERM.\n"
                       "Under systemd (Type=notify) it is ready once it has the world's clock and sees the fleet,\n"
                       "and feeds the unit's watchdog from its main loop (docs/deployment.md).");
  cli.option("robot", "ID", "Robot id, R<class>_<index> (required)", o.robot);
  cli.option("fleet", "FILE", "Fleet file", o.fleet_file);
  cli.option("map", "FILE", "Map file", o.map_file);
  cli.option("domain", "N", "DDS domain id (CYCLONEDDS_URI selects the discovery config)", o.domain);
  hmr::add_dds_join_options(cli, "this robot", o.dds);
  cli.choice("allocator", {"hmr-odta", "hmr-odta+"},
             "The paper's auction, or with hmr-odta+'s move: a request no robot would take (or only late) may\n"
             "      move one request not yet picked up from a robot that then takes it (docs/protocol.md, \"Hand-over\")",
             o.allocator);
  cli.choice("capacity", {"whole-list", "on-board"}, "Eq. 7 as written (whole SRL) or load on board", o.capacity);
  cli.choice("penalty", {"total", "marginal"}, "Winner rule compares total or added penalty", o.penalty);
  cli.option("energy-reserve", "SHARE",
             "Battery share kept beyond the minimum energy ME at every stop: the body's motion costs more than\n"
             "      the plan's estimate (dodging, corners)", o.energy_reserve);
  cli.option("energy-floor", "SHARE",
             "Battery share beyond ME a plan keeps even when it spends the reserve (the body used more than\n"
             "      planned; at most the reserve): the leg to the dock costs more than its estimate too", o.energy_floor);
  cli.choice("travel", {"learned", "fleet", "nominal"},
             "Leg times and energy to plan with: learned from the legs of the robot's class (from the fleet\n"
             "      file's travel model and energy_factor until enough are driven), the fleet file's alone, or\n"
             "      the paper's d/v and eq. 3", o.travel);
  cli.option("bound-quantile", "Q",
             "With learned travel: hard deadlines hold for legs at this quantile of the observed spread", o.bound_quantile);
  cli.choice("bound-sum", {"linear", "quadrature"},
             "How the legs' bounds add up for a hard deadline: every leg at its bound at once, or their\n"
             "      excesses over the expected times in quadrature (independent legs; docs/model.md)", o.bound_sum);
  cli.choice("idle-wait", {"stay", "spread"},
             "Where the robot waits when free: at its place of the fleet spread over the service places\n"
             "      (docs/model.md, \"Where free robots wait\"), or where it is (the paper's)", o.idle_wait);
  cli.choice("monitor", {"on", "off"},
             "Execution monitoring: re-time the plan as the body falls behind, and release for re-auction a\n"
             "      hard request it would deliver late while another robot can still make it", o.monitor);
  cli.choice("urgent-legs", {"on", "off"},
             "While a hard deadline of the plan is at risk (late at the bound), drive with the right of way\n"
             "      in traffic (MotionCommand.urgent; docs/model.md, \"Urgent legs\")", o.urgent_legs);
  cli.option("blocked-after-s", "S",
             "A body that gets under 1 m further in S simulated seconds of driving is blocked: the robot\n"
             "      hands back what it has not picked up and bids on nothing until it moves", o.blocked_after);
  cli.option("stuck-failed-after-s", "S",
             "Blocked for S simulated seconds of driving, the robot reports itself failed: what it has on board\n"
             "      is lost with it, unless it moves on and delivers after all", o.stuck_after);
  cli.option("hard-margin-s", "S",
             "Plan hard drop-offs to arrive at least S simulated seconds before their deadlines;\n"
             "      negative: the fleet file's hard_deadline_margin_s", o.hard_margin);
  cli.option("bid-window-ms", "MS", "Wall time an auction waits for bids", o.bid_window);
  cli.option("reply-window-ms", "MS", "Wall time an offer waits for the winner", o.reply_window);
  cli.option("discovery-grace-ms", "MS", "Wall time without a robot newly seen before taking over auctions of robots not seen", o.grace);
  cli.option("state-period-ms", "MS", "Wall time between state messages", o.state_period);
  cli.flag("no-world", "Run without sim_world: the plan's times are the robot's (simulated on the spot)", o.no_world);
  cli.option("rtf", "X", "With --no-world: real-time factor of the agent's own clock", o.rtf);
  cli.parse_or_exit(argc, argv);
  hmr::require_dds_join_choice(cli, o.dds);
  const auto id = hmr::RobotId::parse(o.robot);
  if (!id) cli.usage_error("--robot needs an id like R0_3, not '" + o.robot + "'");
  o.id = *id;
  return o;
}

// Throws std::runtime_error naming the option that is out of range.
hmr::agent::NodeConfig node_config(const Options& o, hmr::RobotId id, const hmr::Fleet& fleet, const hmr::Map& map) {
  hmr::agent::NodeConfig node;
  node.domain = static_cast<std::uint32_t>(o.domain);
  node.dds_security = o.dds.security_dir;
  node.own_clock = o.no_world;
  node.own_clock_factor = o.rtf;
  hmr::agent::AgentConfig& config = node.agent;
  config.self = id;
  using std::chrono::milliseconds;
  config.bid_window = milliseconds(o.bid_window);
  config.reply_window = milliseconds(o.reply_window);
  config.discovery_grace = milliseconds(o.grace);
  config.state_period = milliseconds(o.state_period);
  config.driven_by_body = !o.no_world;
  config.planning.capacity = o.capacity == "on-board" ? hmr::CapacityRule::on_board : hmr::CapacityRule::whole_list;
  config.planning.energy_reserve = o.energy_reserve;
  if (!(o.energy_floor >= 0.0 && o.energy_floor < 1.0)) throw std::runtime_error("--energy-floor must be in [0, 1)");
  config.execution.energy_floor = o.energy_floor;
  config.planning.travel = o.travel == "nominal" ? hmr::TravelModel{} : fleet.robot_class(id.cls).travel;
  config.learn_travel = o.travel == "learned";
  config.energy_factor = o.travel == "nominal" ? 1.0 : fleet.robot_class(id.cls).energy_factor;
  if (!(o.bound_quantile >= 0.5 && o.bound_quantile <= 1.0)) throw std::runtime_error("--bound-quantile must be in [0.5, 1]");
  config.learning.bound_quantile = o.bound_quantile;
  config.planning.bound_sum = o.bound_sum == "linear" ? hmr::BoundSum::linear : hmr::BoundSum::quadrature;
  // The world's docks queue robots for their slots: a charge may wait up to another charge.
  if (o.travel != "nominal") config.planning.charge_wait_bound = hmr::seconds_to_millis(fleet.energy.charging_time_s);
  if (o.idle_wait == "spread") {
    const std::vector<hmr::RobotId> robots = fleet.robots();
    const auto self = std::find(robots.begin(), robots.end(), id);
    config.execution.waiting_place = hmr::waiting_places(fleet, map)[self - robots.begin()];
  }
  if (o.blocked_after <= 0) throw std::runtime_error("--blocked-after-s must be positive");
  config.blocked_after_ms = static_cast<hmr::Millis>(1000.0 * o.blocked_after);
  if (!(o.stuck_after > 0)) throw std::runtime_error("--stuck-failed-after-s must be positive");
  config.stuck_failed_after_ms = static_cast<hmr::Millis>(1000.0 * o.stuck_after);
  config.monitor_execution = o.monitor == "on";
  config.urgent_legs = o.urgent_legs == "on";
  config.hmr_odta_plus = o.allocator == "hmr-odta+";
  config.planning.hard_deadline_margin =
      static_cast<hmr::Millis>(1000.0 * (o.hard_margin >= 0 ? o.hard_margin : fleet.hard_deadline_margin_s));
  config.winner.penalty = o.penalty == "marginal" ? hmr::PenaltyBasis::marginal : hmr::PenaltyBasis::total;
  return node;
}

// What `systemctl status` says of the robot.
std::string beat_status(const hmr::agent::NodeBeat& beat, const Options& o) {
  if (!beat.has_clock) return "waiting for sim_world's clock on DDS domain " + std::to_string(o.domain);
  const std::string alive = std::to_string(beat.robots_alive) + (beat.robots_alive == 1 ? " robot" : " robots");
  if (!beat.joined) return "has the fleet's clock; discovering the fleet: " + alive + " alive";
  std::string status = "in the fleet: " + alive + " alive, " + std::to_string(beat.auctions_running) +
                       (beat.auctions_running == 1 ? " auction" : " auctions") + " running";
  if (!beat.takes_work) status += "; takes no work (" + std::string(beat.why_not) + ")";
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  hmr::bound_malloc_arenas();
  const Options options = parse_options(argc, argv);
  hmr::block_stop_signals();
  try {
    const hmr::Fleet fleet = hmr::Fleet::load(options.fleet_file);
    const hmr::Map map = hmr::Map::load(options.map_file);
    fleet.check_against(map.distances(), options.fleet_file);
    if (!fleet.contains(options.id))
      throw std::runtime_error("robot " + options.robot + " is not in the fleet " + options.fleet_file);
    hmr::ServiceManager systemd;
    hmr::agent::NodeConfig config = node_config(options, options.id, fleet, map);
    config.on_beat = [&systemd, &options, ready = false, last_status = std::string()](
                         const hmr::agent::NodeBeat& beat) mutable {
      systemd.feed_watchdog();  // from the node's own loop: a hung loop starves the watchdog
      if (!systemd.supervised()) return;
      const std::string status = beat_status(beat, options);
      if (!ready && beat.has_clock && beat.joined) {
        systemd.ready(status);
        ready = true;
      } else if (status != last_status) {
        systemd.status(status);
      }
      last_status = status;
    };
    hmr::agent::AgentNode node(std::move(config), fleet, map);
    hmr::on_stop_signal([&node, &systemd](const char* signal) {
      systemd.stopping(std::string("stopping on ") + signal);
      node.stop();
    });
    node.run();
  } catch (const std::exception& e) {
    std::cerr << hmr::log_prefix(hmr::LogPriority::err) << "robot_agent " << options.robot << ": " << e.what() << "\n";
    return 1;
  }
  return 0;
}
