// A day of the queue for the metrics tests: requests in every status, awards at known
// latencies, a late delivery, two robots heard.
#pragma once

#include "server_support.hpp"

namespace hmr::server::test {

// Two requests awarded (0.5 s and 4 s after arrival), one delivered 30 s late, one pending, one
// cancelled, one rejected; two robots heard.
inline void make_a_day(Stack& stack, RecordingLink& link, httplib::Client& client) {
  for (int i = 0; i < 5; ++i) ASSERT_EQ(post(client, good_request())->status, 201);  // all at 0 s
  stack.service.on_awarded(1, RobotId{1, 0}, 500);
  stack.service.on_awarded(2, RobotId{1, 1}, 4000);
  TaskEvent e;
  e.kind = TaskEvent::Kind::picked_up;
  e.robot = {1, 0};
  e.request = 1;
  e.t = 9000;
  stack.service.on_task_event(e);
  e.kind = TaskEvent::Kind::delivered;
  e.t = 430000;  // deadline 400 s
  e.penalty = 30000;
  stack.service.on_task_event(e);
  link.time = 1000;
  ASSERT_EQ(client.Delete("/api/v1/requests/3")->status, 200);
  stack.service.on_rejected(4, "hard deadline missed", 2000);
  stack.service.on_robot_state({{"robot", "R1_0"}, {"alive", true}, {"time_s", 1.0}, {"energy_j", 0.0},
                                {"load_kg", 0.0}, {"status", "free"}});
  stack.service.on_robot_state({{"robot", "R1_1"}, {"alive", true}, {"time_s", 1.0},
                                {"energy_j", fleet().robot_class(1).initial_energy_j / 2}, {"load_kg", 5.0},
                                {"status", "busy"}});
}

}  // namespace hmr::server::test
