// An in-process, discrete-event run of the whole fleet on a request stream: at each arrival every
// robot is advanced to that time, an allocation policy decides who gets the request (HMR-ODTA's
// auction, algorithms 1 and 4, unless told otherwise), and robots drive their schedules through
// RobotExecution. Deterministic; no clock or threads.
#pragma once

#include <optional>
#include <vector>

#include "hmr/auction.hpp"
#include "hmr/distance_table.hpp"
#include "hmr/energy.hpp"
#include "hmr/eval/allocator.hpp"
#include "hmr/eval/floor_model.hpp"
#include "hmr/execution.hpp"
#include "hmr/fleet.hpp"
#include "hmr/map.hpp"
#include "hmr/planner.hpp"

namespace hmr {

struct SimulationOptions {
  PlanningOptions planning;
  // Each class plans with its fleet file's travel model and energy factor (what `robot_agent
  // --travel fleet` does) instead of planning.travel and eq. 3 as it stands.
  bool class_travel = false;
  // Where each robot (in Fleet::robots() order) waits when free, as `robot_agent --idle-wait
  // spread` does (hmr/waiting_places.hpp); empty: where it is, as the paper's.
  std::vector<LocationId> waiting_places;
  WinnerRule winner;
  ExecutionOptions execution;
  BidMethod bid_method = BidMethod::fast;
  std::uint64_t seed = 1;  // of the stochastic allocators (ga-mr), mixed with each request id
  // Execution on a floor fitted from live runs instead of the paper's ideal one: each leg takes
  // and draws what the class's draws for its kind of leg say (seeded by `seed` and the robot;
  // hmr/eval/floor_model.hpp), a robot learns of a late leg at its planned end
  // (re-timing its plan and releasing hard requests it would deliver late while a robot at the
  // pickup could still make them, as robot_agent --monitor on does), requests a robot drops are
  // auctioned again, and every award comes the model's delay after its request.
  std::optional<FloorModel> floor;
  // On a floor model, each class learns its travel times from its legs and re-plans with them,
  // as the agents do (robot_agent --travel learned, their default).
  bool floor_learning = true;
};

// A run planned as the agents plan by default (robot_agent: the fleet file's travel models and
// energy factors, leg bounds in quadrature, free robots spread over the service places) and
// executed on `floor`: the in-process prediction of the live fleet.
SimulationOptions as_the_agents_on(FloorModel floor, const Fleet& fleet, const Map& map);

struct RequestOutcome {
  enum class State { in_progress, completed, rejected };
  RequestId id = 0;
  State state = State::rejected;
  RobotId robot;                       // completed only
  Millis awarded = 0, picked_up = 0, delivered = 0;
  Millis penalty = 0;                  // eq. 1, completed only
  Infeasibility reason = Infeasibility::none;  // rejected: the best reason any robot gave
};

struct RobotEvent {
  RobotId robot;
  ExecutionEvent event;
};

struct SimulationResult {
  std::vector<RequestOutcome> outcomes;  // in request order
  std::vector<RobotEvent> events;        // in time order
  std::size_t completed = 0, rejected = 0;
  Millis total_penalty = 0;              // eq. 10 over completed requests
  Millis makespan = 0;                   // last delivery
  std::size_t transfers = 0;             // awarded requests moved to another robot (hmr-odta+)
  std::size_t reauctions = 0;            // on a floor model: requests dropped or released, auctioned again
  double mean_penalty_s() const {
    return completed ? millis_to_seconds(total_penalty) / static_cast<double>(completed) : 0.0;
  }
};

class FleetSimulator {
 public:
  FleetSimulator(const Fleet& fleet, const DistanceTable& map, SimulationOptions options = {});
  FleetSimulator(const FleetSimulator&) = delete;  // the planners refer to class_energy_
  FleetSimulator& operator=(const FleetSimulator&) = delete;
  // `requests` sorted by arrival. Runs until every accepted request is delivered.
  SimulationResult run(const std::vector<ServiceRequest>& requests, const AllocationPolicy& policy) const;
  // HMR-ODTA: the auction with the options' winner rule and bid method.
  SimulationResult run(const std::vector<ServiceRequest>& requests) const;

 private:
  // Every robot at its class's dock at t = 0 with a full battery.
  std::vector<RobotExecution> starting_robots() const;
  SimulationResult run_on_floor(const std::vector<ServiceRequest>& requests, const AllocationPolicy& policy) const;
  static void count_outcomes(SimulationResult& result);

  const Fleet& fleet_;
  const DistanceTable& map_;
  SimulationOptions options_;
  EnergyModel energy_;                    // eq. 3 as the paper has it: what ideal bodies draw
  std::vector<EnergyModel> class_energy_;  // what each class plans with
  std::vector<RobotPlanner> planners_;     // one per class
};

}  // namespace hmr
