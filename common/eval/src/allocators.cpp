#include "hmr/eval/allocators.hpp"

#include <algorithm>
#include <array>
#include <stdexcept>

#include "hmr/eval/allocation_policies.hpp"
#include "hmr/eval/offline_allocator.hpp"

namespace hmr {

namespace {

using Runner = SimulationResult (*)(const Fleet&, const DistanceTable&, const std::vector<ServiceRequest>&,
                                    const SimulationOptions&);

// Every online policy runs through the same simulator; an allocator of another kind (one that
// sees the whole stream in advance, say) is just another Runner.
template <auto make_policy>
SimulationResult online(const Fleet& fleet, const DistanceTable& map, const std::vector<ServiceRequest>& requests,
                        const SimulationOptions& options) {
  return FleetSimulator(fleet, map, options).run(requests, make_policy(options));
}

AuctionPolicy hmr_odta(const SimulationOptions& o) { return AuctionPolicy(o.winner, o.bid_method); }
PlusPolicy hmr_odta_plus(const SimulationOptions& o) { return PlusPolicy(PlusOptions{}, o.bid_method); }
EepiPolicy eepi(const SimulationOptions& o) { return EepiPolicy(o.bid_method); }
GeneticPolicy ga_mr(const SimulationOptions& o) {
  GeneticOptions ga;
  ga.seed = o.seed;
  return GeneticPolicy(ga, o.bid_method);
}
GreedyNearestPolicy greedy_nearest(const SimulationOptions& o) { return GreedyNearestPolicy(o.bid_method); }

SimulationResult offline(const Fleet& fleet, const DistanceTable& map, const std::vector<ServiceRequest>& requests,
                         const SimulationOptions& options) {
  return simulate_offline(fleet, map, requests, options);
}

struct Entry {
  std::string_view name;
  Runner run;
};

// In the order allocator_names() lists them: an allocator is one line here.
constexpr std::array kAllocators{
    Entry{"hmr-odta", online<hmr_odta>},
    Entry{"hmr-odta+", online<hmr_odta_plus>},
    Entry{"eepi", online<eepi>},
    Entry{"ga-mr", online<ga_mr>},
    Entry{"greedy-nearest", online<greedy_nearest>},
    Entry{"offline", offline},
};

}  // namespace

const std::vector<std::string>& allocator_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const Entry& e : kAllocators) out.emplace_back(e.name);
    return out;
  }();
  return names;
}

bool is_allocator(std::string_view name) {
  const auto& names = allocator_names();
  return std::find(names.begin(), names.end(), name) != names.end();
}

SimulationResult simulate(std::string_view allocator, const Fleet& fleet, const DistanceTable& map,
                          const std::vector<ServiceRequest>& requests, const SimulationOptions& options) {
  for (const Entry& e : kAllocators)
    if (e.name == allocator) return e.run(fleet, map, requests, options);
  throw std::invalid_argument("unknown allocator '" + std::string(allocator) + "'");
}

}  // namespace hmr
