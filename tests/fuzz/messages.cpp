// The fleet's messages as a receiver takes them from DDS, any field any value: the plausibility
// check every receiver runs, then, for a plausible request, its conversion to the allocator's.
// Neither may crash; a request that converts names what the fleet and map have.
#include "fuzz_support.hpp"
#include "hmr/msg/checks.hpp"
#include "hmr/msg/request_messages.hpp"

namespace {

using hmr::fuzz::Input;
namespace msg = hmr::msg;

msg::ServiceRequest request(Input& in) {
  msg::ServiceRequest r;
  r.id = in.number<std::int64_t>();
  r.pickup = in.text();
  r.dropoff = in.text();
  r.type = in.text();
  r.demand_kg = in.real();
  r.arrival_ms = in.number<std::int64_t>();
  r.earliest_ms = in.number<std::int64_t>();
  r.deadline_ms = in.number<std::int64_t>();
  r.constraint = in.number<std::uint8_t>() % 2 ? hmr::TimeConstraint::soft : hmr::TimeConstraint::hard;
  r.priority = static_cast<hmr::Priority>(in.number<std::uint8_t>() % 3);
  return r;
}

template <class M>
void check(const M& m) {
  (void)msg::implausible(m, hmr::fuzz::fleet(), hmr::fuzz::map().distances());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Input in(data, size);
  const auto& fleet = hmr::fuzz::fleet();
  const auto& map = hmr::fuzz::map().distances();
  switch (in.number<std::uint8_t>() % 8) {
    case 0: {
      const msg::ServiceRequest r = request(in);
      if (msg::implausible(r, fleet, map).empty()) {
        const auto converted = hmr::from_message(r, fleet, map);
        if (!converted || converted->pickup == hmr::kNoLocation || converted->type >= fleet.types.size()) __builtin_trap();
      }
      break;
    }
    case 1: check(msg::Bid{in.number<std::int64_t>(), in.number<std::uint32_t>(), in.text(),
                           static_cast<hmr::Infeasibility>(in.number<std::uint8_t>() % 5), in.number<std::int64_t>(),
                           in.number<std::int64_t>(), in.number<std::int64_t>(), in.real(), in.real(), in.real(),
                           in.number<std::uint32_t>(), in.text(), in.number<std::int64_t>(), in.number<std::int64_t>(),
                           in.number<std::int64_t>()});
      break;
    case 2: check(msg::Award{in.number<std::int64_t>(), in.number<std::uint32_t>(), in.text(), in.text(),
                             in.number<std::uint8_t>() % 2 ? msg::AwardState::ASSIGNED : msg::AwardState::REJECTED,
                             hmr::Infeasibility::none, in.number<std::int64_t>()});
      break;
    case 3: check(msg::TaskEvent{in.text(), in.number<std::uint64_t>(),
                                 static_cast<hmr::TaskEventKind>(in.number<std::uint8_t>() % 6), in.number<std::int64_t>(),
                                 in.number<std::int64_t>(), in.text(), in.real(), in.real(), in.number<std::int64_t>()});
      break;
    case 4: {
      msg::RobotState s{in.text(), in.number<std::int64_t>(), in.real(), in.real(), in.real(), in.real(), in.real()};
      s.location = in.text();
      for (int i = in.number<std::uint8_t>() % 8; i > 0; --i) s.srl.push_back(in.number<std::int64_t>());
      s.fleet_seen = in.number<std::uint32_t>();
      check(s);
      break;
    }
    case 5: {
      msg::MotionCommand c{in.text(), in.number<std::uint32_t>(), msg::MotionGoal::FOLLOW};
      for (int i = in.number<std::uint8_t>() % 8; i > 0; --i) c.path.push_back({in.real(), in.real()});
      c.max_speed_mps = in.real();
      c.load_kg = in.real();
      c.charge_ms = in.number<std::int64_t>();
      check(c);
      break;
    }
    case 6: {
      msg::AuctionCall call{in.number<std::int64_t>(), in.number<std::uint32_t>(), in.number<std::uint32_t>(), in.text(),
                            in.number<std::int64_t>(), request(in), in.text()};
      check(call);
      break;
    }
    default: check(msg::WorldRobot{in.text(), in.number<std::int64_t>(), in.real(), in.real(), in.real(), in.real(),
                                   in.real(), false, in.number<std::uint32_t>(), false});
  }
  return 0;
}
