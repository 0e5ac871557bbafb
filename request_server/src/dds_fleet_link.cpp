#include "hmr/server/dds_fleet_link.hpp"

#include "hmr/msg/checks.hpp"

#include <algorithm>
#include <cstdio>
#include <thread>

#include <chrono>

#include <nlohmann/json.hpp>

#include "hmr/auction.hpp"
#include "hmr/dds/topics.hpp"
#include "hmr/msg/request_messages.hpp"
#include "hmr/server/request_service.hpp"

namespace hmr::server {

DdsFleetLink::DdsFleetLink(std::uint32_t domain, const Fleet& fleet, const DistanceTable& map, Millis start,
                           const std::filesystem::path& dds_security)
    : fleet_(fleet),
      map_(map),
      participant_(dds::join_domain(domain, dds_security, "request_server")),
      requests_(dds::make_writer<msg::ServiceRequest>(participant_)),
      notices_([&] {
        // Every partition a notice may go to, made up front: a writer made at the first request
        // would lose it to readers it has not matched yet (the topic is volatile).
        std::map<std::string, dds::Writer<msg::RequestNotice>> writers;
        for (int c = 0; c < static_cast<int>(fleet.classes.size()); ++c) {
          const auto add = [&](const std::string& partition) {
            writers.emplace(partition, dds::make_writer<msg::RequestNotice>(participant_, partition));
          };
          add(dds::auctioneer_partition(c));
          for (int g = 0; g < std::min(dds::kAuctioneerGroups, fleet.robot_class(c).robot_count); ++g)
            add(dds::auctioneer_partition(c, g));
        }
        return writers;
      }()),
      cancels_(dds::make_writer<msg::RequestCancel>(participant_)),
      awards_(dds::make_reader<msg::Award>(participant_)),
      events_(dds::make_reader<msg::TaskEvent>(participant_)),
      states_(dds::make_reader<msg::RobotState>(participant_)),
      clocks_(dds::make_reader<msg::Clock>(participant_)),
      stop_(participant_),
      // Counts on from `start` until the world's clock is heard: its wall start is `start` ago.
      clock_(WallClock::now() - std::chrono::milliseconds(start)),
      start_(start) {}

DdsFleetLink::~DdsFleetLink() {
  stop_.trigger();
  if (receiver_.joinable()) receiver_.join();
}

void DdsFleetLink::attach(RequestService& service) {
  receiver_ = std::thread([this, &service] { receive(service); });
}

void DdsFleetLink::publish_request(const ServiceRequest& request) {
  {
    std::lock_guard lock(held_mutex_);
    held_.erase(request.id);  // written now
  }
  requests_.write(to_message(request, fleet_, map_));
}

void DdsFleetLink::announce_request(const ServiceRequest& request) {
  const msg::ServiceRequest message = to_message(request, fleet_, map_);
  // Its first bidders are whole classes (their class partition reaches those 20 processes); its
  // auctioneer, when of another class, through its bid group (5 processes). 25 processes at
  // most take it in now instead of all 82 (docs/protocol.md, "hmr/request_notices").
  {
    // Held before the notices go: an award that comes back at once finds it.
    std::lock_guard lock(held_mutex_);
    held_[request.id] = {message, std::chrono::steady_clock::now() + kAnnounceDelay};
  }
  const std::vector<int> first = bidding_classes(fleet_, request.type, 0);
  for (int c : first) notices_.at(dds::auctioneer_partition(c)).write_once({request.id, message});
  const RobotId chosen = auctioneer(request.id, fleet_);
  if (std::find(first.begin(), first.end(), chosen.cls) == first.end())
    notices_.at(dds::auctioneer_partition(chosen.cls, dds::auctioneer_group(chosen.index))).write_once({request.id, message});
}

void DdsFleetLink::publish_held(std::optional<RequestId> id) {
  std::vector<msg::ServiceRequest> due;
  {
    std::lock_guard lock(held_mutex_);
    const auto now = std::chrono::steady_clock::now();
    for (auto it = held_.begin(); it != held_.end();) {
      if (it->first == id || it->second.due <= now) {
        due.push_back(std::move(it->second.message));
        it = held_.erase(it);
      } else {
        ++it;
      }
    }
  }
  for (const auto& m : due) requests_.write(m);
}

void DdsFleetLink::publish_cancel(RequestId id, Millis t) { cancels_.write({id, t}); }

void DdsFleetLink::retract(RequestId id) {
  {
    // Resolved before the fleet was told: nobody who does not know it yet needs to.
    std::lock_guard lock(held_mutex_);
    if (held_.erase(id)) return;
  }
  // Disposed instances leave the transient-local history: agents started later never see them.
  // Unregistered too, so that no reader keeps the instance of a resolved request (every agent
  // held one per request ever posted), and the agents retire their awards of it (agent_node).
  msg::ServiceRequest key;
  key.id = id;
  requests_.dispose(key);
  requests_.unregister(key);
}

Millis DdsFleetLink::now() const {
  std::lock_guard lock(clock_mutex_);
  return std::max(clock_.now(WallClock::now()), start_);
}

bool DdsFleetLink::wait_for_world(std::chrono::milliseconds timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    {
      std::lock_guard lock(clock_mutex_);
      if (clock_.world_present()) return true;
    }
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

double DdsFleetLink::real_time_factor() const {
  std::lock_guard lock(clock_mutex_);
  return clock_.real_time_factor();
}

void DdsFleetLink::receive(RequestService& service) {
  dds::WaitSet waitset(participant_);
  waitset.attach(awards_);
  waitset.attach(events_);
  waitset.attach(states_);
  waitset.attach(clocks_);
  const auto stop_id = waitset.attach(stop_);
  while (true) {
    bool holding = false;
    {
      std::lock_guard lock(held_mutex_);
      holding = !held_.empty();
    }
    // While requests are held back, often enough to write them on time (within 50 ms).
    const auto ready = waitset.wait(std::chrono::milliseconds(holding ? 50 : 500));
    if (std::find(ready.begin(), ready.end(), stop_id) != ready.end()) return;
    publish_held(std::nullopt);
    {
      const auto clocks = plausible(clocks_.take());
      std::lock_guard lock(clock_mutex_);
      for (const auto& c : clocks) clock_.on_clock(c, WallClock::now());
    }
    for (const msg::Award& a : plausible(awards_.take())) {
      publish_held(a.request_id);  // allocated: now the whole fleet may learn it
      if (a.state == msg::AwardState::ASSIGNED) {
        if (const auto robot = RobotId::parse(a.robot))
          service.on_awarded(a.request_id, *robot, a.time_ms, a.round, RobotId::parse(a.auctioneer));
      } else if (a.state == msg::AwardState::REJECTED) {
        service.on_rejected(a.request_id, to_string(a.reason), a.time_ms, a.round);
      }
    }
    for (const msg::TaskEvent& e : plausible(events_.take())) {
      const auto robot = RobotId::parse(e.robot);
      if (!robot) continue;
      TaskEvent event;
      event.kind = e.kind;
      event.robot = *robot;
      event.request = e.request_id;
      event.t = e.time_ms;
      event.location = e.location;
      event.energy_j = e.energy_j;
      event.load_kg = e.load_kg;
      event.penalty = e.penalty_ms;
      service.on_task_event(event);
    }
    for (const auto& s : states_.take_samples()) {
      // A disposal carries only the key; a state with data must be one a robot could report.
      const auto robot = RobotId::parse(s.data.robot);
      const std::string why = s.valid_data ? msg::implausible(s.data, fleet_, map_)
                                           : (robot && fleet_.contains(*robot) ? "" : "robot state of '" + s.data.robot + "': not a robot of the fleet");
      if (!why.empty()) {
        std::fprintf(stderr, "request_server: dropped %s\n", why.c_str());
        continue;
      }
      nlohmann::json state = {{"robot", s.data.robot}, {"alive", s.instance_state == dds::InstanceState::alive}};
      if (s.valid_data) {
        state.update({{"time_s", millis_to_seconds(s.data.time_ms)},
                      {"x", s.data.x},
                      {"y", s.data.y},
                      {"yaw", s.data.yaw},
                      {"energy_j", s.data.energy_j},
                      {"load_kg", s.data.load_kg},
                      {"status", to_string(s.data.status)},
                      {"location", s.data.location},
                      {"srl", s.data.srl},
                      {"plan_version", s.data.plan_version},
                      {"fleet_seen", s.data.fleet_seen}});
      }
      // One state the service cannot take must not stop the server (seen once, under a load
      // average of 140: an nlohmann type_error 312 from merging a state): logged with the state.
      try {
        service.on_robot_state(state);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "request_server: robot state %s not taken: %s\n", state.dump().c_str(), e.what());
      }
    }
  }
}

template <class M>
std::vector<M> DdsFleetLink::plausible(std::vector<M> taken) const {
  return msg::plausible(std::move(taken), fleet_, map_,
                        [](const std::string& why) { std::fprintf(stderr, "request_server: %s\n", why.c_str()); });
}

}  // namespace hmr::server
