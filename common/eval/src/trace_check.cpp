#include "hmr/eval/trace_check.hpp"

#include <algorithm>
#include <cstdio>
#include <optional>
#include <set>

namespace hmr {

namespace {

// Times in the trace are milliseconds written as seconds: a millisecond either way is rounding.
constexpr Millis kRounding = 1;
// A body has arrived at a place within 2 m of its point where others crowd it (docs/world.md,
// "crowded arrival"), and waiting there traffic may nudge it 0.3 m further before it drives back
// ("station"): a leg between two places may be this much shorter at each end. (With 2 m alone a
// live CL0 leg of 9.0 m between crowded places was flagged at 1.504 m/s.)
constexpr double kArrivalRadiusM = 2.3;

std::string at(Millis t) {
  char text[32];
  std::snprintf(text, sizeof text, "t=%.3f s", millis_to_seconds(t));
  return text;
}

struct RequestLife {
  std::set<RobotId> awarded;  // every robot it was awarded to, in any round
  std::optional<RobotId> picked_up_by, delivered_by;
  bool final = false;
};

struct RobotTrack {
  std::optional<LocationId> at;
  Millis since = 0;
};

class Checker {
 public:
  Checker(const std::map<RequestId, RequestWindow>& windows, const Fleet& fleet, const Map& map)
      : windows_(windows), fleet_(fleet), map_(map) {}

  void check(const TraceRecord& r) {
    if (r.request) request(r);
    if (r.robot && fleet_.contains(*r.robot)) robot(r);
  }

  std::vector<std::string> finish() {
    for (const auto& [id, life] : lives_)
      if (!life.final) problems_.push_back("request " + std::to_string(id) + " never became final");
    return std::move(problems_);
  }

 private:
  void request(const TraceRecord& r) {
    const RequestId id = *r.request;
    RequestLife& life = lives_[id];
    const std::string name = "request " + std::to_string(id);
    if (r.event == "awarded" || r.event == "reassigned") {
      if (r.robot) life.awarded.insert(*r.robot);
    } else if (r.event == "picked_up" && r.robot) {
      if (life.picked_up_by)
        problems_.push_back(name + " picked up again by " + r.robot->str() + " at " + at(r.t) + " (first by " +
                            life.picked_up_by->str() + ")");
      life.picked_up_by = *r.robot;
      const auto window = windows_.find(id);
      if (window != windows_.end() && r.t < window->second.earliest - kRounding)
        problems_.push_back(name + " picked up at " + at(r.t) + ", before its earliest time " +
                            at(window->second.earliest));
    } else if (r.event == "delivered" && r.robot) {
      if (life.delivered_by) problems_.push_back(name + " delivered twice, again by " + r.robot->str() + " at " + at(r.t));
      if (life.picked_up_by != r.robot)
        problems_.push_back(name + " delivered by " + r.robot->str() + " at " + at(r.t) + ", picked up by " +
                            (life.picked_up_by ? life.picked_up_by->str() : std::string("nobody")));
      if (!life.awarded.contains(*r.robot))
        problems_.push_back(name + " delivered by " + r.robot->str() + ", never awarded to it");
      life.delivered_by = *r.robot;
    }
    if (r.event == "delivered" || r.event == "rejected" || r.event == "cancelled") life.final = true;
  }

  void robot(const TraceRecord& r) {
    const RobotClass& cls = fleet_.robot_class(r.robot->cls);
    if (r.load_kg && *r.load_kg > cls.capacity_kg + 1e-6) {
      char text[64];
      std::snprintf(text, sizeof text, " carried %.1f kg (capacity %.1f kg)", *r.load_kg, cls.capacity_kg);
      problems_.push_back(r.robot->str() + text + " at " + at(r.t));
    }
    // A robot lets a request go (dropped) wherever it is, on a leg too: the event names the last
    // place it reached, which is no visit.
    if (!r.location || r.event == "received" || r.event == "robot_failed" || r.event == "dropped") return;
    const LocationId here = map_.find(*r.location);
    if (here == kNoLocation) return;
    RobotTrack& track = tracks_[*r.robot];
    if (track.at && *track.at != here) {
      const double meters = (map_.location(here).position - map_.location(*track.at).position).norm();
      const Millis fastest = seconds_to_millis(std::max(0.0, meters - 2 * kArrivalRadiusM) / cls.speed_mps);
      if (r.t - track.since < fastest - kRounding) {
        char text[160];
        std::snprintf(text, sizeof text, " went %s -> %s (%.1f m straight) in %.3f s, faster than %.2f m/s allows",
                      map_.location(*track.at).name.c_str(), r.location->c_str(), meters,
                      millis_to_seconds(r.t - track.since), cls.speed_mps);
        problems_.push_back(r.robot->str() + text + " at " + at(r.t));
      }
    }
    track.at = here;
    track.since = r.t;
  }

  const std::map<RequestId, RequestWindow>& windows_;
  const Fleet& fleet_;
  const Map& map_;
  std::map<RequestId, RequestLife> lives_;
  std::map<RobotId, RobotTrack> tracks_;
  std::vector<std::string> problems_;
};

}  // namespace

std::vector<std::string> check_trace(const std::vector<TraceRecord>& records,
                                     const std::map<RequestId, RequestWindow>& windows, const Fleet& fleet,
                                     const Map& map) {
  Checker checker(windows, fleet, map);
  for (const TraceRecord& r : records) checker.check(r);
  return checker.finish();
}

}  // namespace hmr
