#include "hmr/server/fleet_link.hpp"

namespace hmr::server {

StandaloneLink::StandaloneLink(Millis start) : start_(start), origin_(std::chrono::steady_clock::now()) {}

Millis StandaloneLink::now() const {
  const auto elapsed = std::chrono::steady_clock::now() - origin_;
  return start_ + std::chrono::duration_cast<std::chrono::milliseconds>(elapsed).count();
}

}  // namespace hmr::server
