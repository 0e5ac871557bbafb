#include "hmr/schedule.hpp"

#include <stdexcept>

namespace hmr {

const char* to_string(Infeasibility reason) {
  switch (reason) {
    case Infeasibility::none: return "feasible";
    case Infeasibility::type: return "type not served";
    case Infeasibility::capacity: return "capacity exceeded";
    case Infeasibility::energy: return "not enough energy";
    case Infeasibility::deadline: return "hard deadline missed";
  }
  return "unknown";
}

std::vector<Stop> stops_in_list_order(const std::vector<ScheduledRequest>& srl) {
  std::vector<Stop> stops;
  for (std::size_t i = 0; i < srl.size(); ++i) {
    if (!srl[i].picked_up) stops.push_back({static_cast<std::uint16_t>(i), StopKind::pickup});
    stops.push_back({static_cast<std::uint16_t>(i), StopKind::dropoff});
  }
  return stops;
}

std::vector<Stop> with_insertion(const std::vector<Stop>& sequence, std::uint16_t request, std::size_t pickup_position,
                                 std::size_t dropoff_position) {
  if (!(pickup_position < dropoff_position && dropoff_position <= sequence.size() + 1))
    throw std::invalid_argument("with_insertion: positions out of order or range");
  std::vector<Stop> out;
  out.reserve(sequence.size() + 2);
  out.insert(out.end(), sequence.begin(), sequence.begin() + static_cast<std::ptrdiff_t>(pickup_position));
  out.push_back({request, StopKind::pickup});
  out.insert(out.end(), sequence.begin() + static_cast<std::ptrdiff_t>(pickup_position),
             sequence.begin() + static_cast<std::ptrdiff_t>(dropoff_position - 1));
  out.push_back({request, StopKind::dropoff});
  out.insert(out.end(), sequence.begin() + static_cast<std::ptrdiff_t>(dropoff_position - 1), sequence.end());
  return out;
}

}  // namespace hmr
