// A service request as it travels between processes (msg::ServiceRequest names places and
// types) and as the allocator holds it (ids into the map and fleet). One place for both ways.
#pragma once

#include <optional>

#include "hmr/distance_table.hpp"
#include "hmr/fleet.hpp"
#include "hmr/msg/messages.hpp"
#include "hmr/request.hpp"

namespace hmr {

msg::ServiceRequest to_message(const ServiceRequest& request, const Fleet& fleet, const DistanceTable& map);
// Nothing when the message names a place or type this map or fleet does not have.
std::optional<ServiceRequest> from_message(const msg::ServiceRequest& message, const Fleet& fleet,
                                           const DistanceTable& map);

}  // namespace hmr
