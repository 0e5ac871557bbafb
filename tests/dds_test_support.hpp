// Waiting helpers for the DDS tests: block on a WaitSet, or poll, always against a deadline.
#pragma once

#include <algorithm>
#include <chrono>
#include <functional>
#include <thread>
#include <vector>

#include "hmr/dds/entities.hpp"

namespace hmr::test {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

inline milliseconds left_until(Clock::time_point deadline) {
  return std::max(milliseconds(0), std::chrono::duration_cast<milliseconds>(deadline - Clock::now()));
}

// Takes samples (valid or not) until `done` holds for what was taken, or the timeout passes.
template <class M>
std::vector<dds::Sample<M>> take_samples_until(dds::Participant& participant, dds::Reader<M>& reader,
                                               const std::function<bool(const std::vector<dds::Sample<M>>&)>& done,
                                               milliseconds timeout = milliseconds(10000)) {
  dds::WaitSet waitset(participant);
  waitset.attach(reader);
  const auto deadline = Clock::now() + timeout;
  std::vector<dds::Sample<M>> got;
  for (;;) {
    for (auto& s : reader.take_samples()) got.push_back(std::move(s));
    if (done(got) || Clock::now() >= deadline) return got;
    waitset.wait(left_until(deadline));
  }
}

// Takes valid samples until there are at least n, or the timeout passes.
template <class M>
std::vector<M> take_at_least(dds::Participant& participant, dds::Reader<M>& reader, std::size_t n,
                             milliseconds timeout = milliseconds(10000)) {
  std::vector<M> out;
  const auto samples = take_samples_until<M>(
      participant, reader,
      [n](const std::vector<dds::Sample<M>>& got) {
        std::size_t valid = 0;
        for (const auto& s : got) valid += s.valid_data;
        return valid >= n;
      },
      timeout);
  for (const auto& s : samples)
    if (s.valid_data) out.push_back(s.data);
  return out;
}

// Polls `done` until it holds or the timeout passes; true when it held.
inline bool poll_until(const std::function<bool()>& done, milliseconds timeout = milliseconds(10000),
                       milliseconds period = milliseconds(5)) {
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    if (done()) return true;
    if (Clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::min(period, left_until(deadline)));
  }
}

}  // namespace hmr::test
