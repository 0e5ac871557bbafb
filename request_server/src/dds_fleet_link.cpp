#include "hmr/server/dds_fleet_link.hpp"

#include <cstdio>
#include <thread>

#include <chrono>

#include <nlohmann/json.hpp>

#include "hmr/request_messages.hpp"
#include "hmr/server/request_service.hpp"
#include "hmr/topics.hpp"

namespace hmr::server {

namespace {

Millis wall_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

std::optional<TaskEvent::Kind> kind_of(msg::TaskEventKind k) {
  switch (k) {
    case msg::TaskEventKind::PICKED_UP: return TaskEvent::Kind::picked_up;
    case msg::TaskEventKind::DELIVERED: return TaskEvent::Kind::delivered;
    case msg::TaskEventKind::CHARGE_START: return TaskEvent::Kind::charge_start;
    case msg::TaskEventKind::CHARGE_END: return TaskEvent::Kind::charge_end;
    case msg::TaskEventKind::DROPPED: return TaskEvent::Kind::dropped;
    case msg::TaskEventKind::ROBOT_FAILED: return TaskEvent::Kind::robot_failed;
  }
  return std::nullopt;
}

const char* status_text(msg::RobotStatus s) {
  switch (s) {
    case msg::RobotStatus::FREE: return "free";
    case msg::RobotStatus::BUSY: return "busy";
    case msg::RobotStatus::CHARGING: return "charging";
    case msg::RobotStatus::FAILED: return "failed";
  }
  return "unknown";
}

}  // namespace

DdsFleetLink::DdsFleetLink(std::uint32_t domain, const Fleet& fleet, const DistanceTable& map, Millis start)
    : fleet_(fleet),
      map_(map),
      participant_(domain),
      requests_(dds::make_writer<msg::ServiceRequest>(participant_)),
      cancels_(dds::make_writer<msg::RequestCancel>(participant_)),
      awards_(dds::make_reader<msg::Award>(participant_)),
      events_(dds::make_reader<msg::TaskEvent>(participant_)),
      states_(dds::make_reader<msg::RobotState>(participant_)),
      clocks_(dds::make_reader<msg::Clock>(participant_)),
      stop_(participant_),
      clock_(wall_ms() - start),  // counts on from `start` until the world's clock is heard
      start_(start) {}

DdsFleetLink::~DdsFleetLink() {
  stop_.trigger();
  if (receiver_.joinable()) receiver_.join();
}

void DdsFleetLink::attach(RequestService& service) {
  receiver_ = std::thread([this, &service] { receive(service); });
}

void DdsFleetLink::publish_request(const ServiceRequest& request) { requests_.write(to_message(request, fleet_, map_)); }

void DdsFleetLink::publish_cancel(RequestId id, Millis t) { cancels_.write({id, t}); }

void DdsFleetLink::retract(RequestId id) {
  // Disposed instances leave the transient-local history: agents started later never see them.
  msg::ServiceRequest key;
  key.id = id;
  requests_.dispose(key);
}

Millis DdsFleetLink::now() const {
  std::lock_guard lock(clock_mutex_);
  return std::max(clock_.now(wall_ms()), start_);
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
    const auto ready = waitset.wait(std::chrono::milliseconds(500));
    if (std::find(ready.begin(), ready.end(), stop_id) != ready.end()) return;
    {
      const auto clocks = clocks_.take();
      std::lock_guard lock(clock_mutex_);
      for (const auto& c : clocks) clock_.on_clock(c, wall_ms());
    }
    for (const msg::Award& a : awards_.take()) {
      if (a.state == msg::AwardState::ASSIGNED) {
        if (const auto robot = RobotId::parse(a.robot)) service.on_awarded(a.request_id, *robot, a.time_ms);
      } else if (a.state == msg::AwardState::REJECTED) {
        service.on_rejected(a.request_id, to_string(from_message(a.reason)), a.time_ms);
      }
    }
    for (const msg::TaskEvent& e : events_.take()) {
      const auto robot = RobotId::parse(e.robot);
      const auto kind = kind_of(e.kind);
      if (!robot || !kind) continue;
      TaskEvent event;
      event.kind = *kind;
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
      nlohmann::json state = {{"robot", s.data.robot}, {"alive", s.instance_state == dds::InstanceState::alive}};
      if (s.valid_data) {
        state.update({{"time_s", millis_to_seconds(s.data.time_ms)},
                      {"x", s.data.x},
                      {"y", s.data.y},
                      {"yaw", s.data.yaw},
                      {"energy_j", s.data.energy_j},
                      {"load_kg", s.data.load_kg},
                      {"status", status_text(s.data.status)},
                      {"location", s.data.location},
                      {"srl", s.data.srl},
                      {"plan_version", s.data.plan_version}});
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

}  // namespace hmr::server
