// The allocation policies compared in the experiments: HMR-ODTA itself and the baselines of the
// paper's section 6 (EEPI, GA-MR) plus a greedy floor. docs/baselines.md gives what the sources
// say of each and every reading chosen here.
#pragma once

#include <cstddef>
#include <cstdint>

#include "hmr/auction.hpp"
#include "hmr/eval/allocator.hpp"

namespace hmr {

// "hmr-odta": every robot bids its best insertion anywhere in its schedule (algorithm 3) and
// algorithm 4 picks the winner; rejected when every bid is infinite.
class AuctionPolicy final : public AllocationPolicy {
 public:
  explicit AuctionPolicy(WinnerRule winner = {}, BidMethod method = BidMethod::fast)
      : winner_(winner), method_(method) {}
  Allocation allocate(Millis now, const ServiceRequest& request, std::span<const RobotExecution> robots) const override;

 private:
  WinnerRule winner_;
  BidMethod method_;
};

// "hmr-odta+": HMR-ODTA's auction plus a re-auction of one request not yet picked up
// (docs/baselines.md, "hmr-odta+", has each option's measured effect).
struct PlusOptions {
  // Algorithm 4 on the total schedule penalty, as the paper (marginal: what the request adds;
  // measured, not better once `relocate` is on, and worse on rejections alone).
  PenaltyBasis penalty = PenaltyBasis::total;
  // A request every robot bids infinity for: try moving one request some robot has not picked up
  // yet to another robot, so that the first can take the new one (an ejection chain of depth 1).
  bool rescue = true;
  // A request that would be late wherever it goes: the same move, when it lowers the fleet's
  // total penalty (the new request's and the moved one's together).
  bool relocate = true;
};

class PlusPolicy final : public AllocationPolicy {
 public:
  explicit PlusPolicy(PlusOptions options = {}, BidMethod method = BidMethod::fast)
      : options_(options), method_(method) {}
  Allocation allocate(Millis now, const ServiceRequest& request, std::span<const RobotExecution> robots) const override;

 private:
  PlusOptions options_;
  BidMethod method_;
};

// "eepi": picks one capable robot with room for the demand by EEPI's cost, on the start and
// execution times it estimates from the end of the robot's plan (straight legs, no charging):
// among robots estimated on time, the one finishing closest to the deadline; else (soft requests
// only) the earliest. That robot appends the request; if its real plan cannot take it, the request is
// rejected, whatever other robots could have done.
class EepiPolicy final : public AllocationPolicy {
 public:
  explicit EepiPolicy(BidMethod method = BidMethod::fast) : method_(method) {}
  Allocation allocate(Millis now, const ServiceRequest& request, std::span<const RobotExecution> robots) const override;

 private:
  BidMethod method_;
};

struct GeneticOptions {
  std::size_t population = 8;
  std::size_t generations = 6;
  double crossover_rate = 0.9;
  // Fitness (lower is better) = seconds to the estimated completion + this × the share of a
  // full battery the robot would lack at the end of its schedule.
  double energy_weight_s = 60.0;
  std::uint64_t seed = 1;  // mixed with each request id
};

// "ga-mr": a genetic algorithm searches the capable robots for the lowest fitness of the
// request appended to their schedules (so each robot serves its requests one after another);
// rejected when no individual it evaluated is feasible.
class GeneticPolicy final : public AllocationPolicy {
 public:
  explicit GeneticPolicy(GeneticOptions options = {}, BidMethod method = BidMethod::fast)
      : options_(options), method_(method) {}
  Allocation allocate(Millis now, const ServiceRequest& request, std::span<const RobotExecution> robots) const override;

 private:
  GeneticOptions options_;
  BidMethod method_;
};

// "greedy-nearest": the nearest free capable robot (by distance to the pickup) that can take the
// request appended; when no free one can, the capable robot that would complete it earliest.
class GreedyNearestPolicy final : public AllocationPolicy {
 public:
  explicit GreedyNearestPolicy(BidMethod method = BidMethod::fast) : method_(method) {}
  Allocation allocate(Millis now, const ServiceRequest& request, std::span<const RobotExecution> robots) const override;

 private:
  BidMethod method_;
};

}  // namespace hmr
