// Whether multicast works on this machine, asked of the kernel the way Cyclone's discovery would
// use it. Shared by the tests that run multicast.xml where it can work and skip (or fall back to
// unicast.xml) where it cannot.
#pragma once

#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

namespace hmr::test {

// Sends one datagram to Cyclone's SPDP group and waits for it to come back over the loopback of
// the interface the kernel picks for multicast: if it does not, neither does Cyclone's discovery.
// Empty when multicast works, else why not.
inline std::string multicast_unavailable() {
  const int rx = socket(AF_INET, SOCK_DGRAM, 0);
  const int tx = socket(AF_INET, SOCK_DGRAM, 0);
  std::string why;
  sockaddr_in addr{};
  socklen_t len = sizeof addr;
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_ANY);
  ip_mreq group{};
  group.imr_multiaddr.s_addr = htonl(0xEFFF0001);  // 239.255.0.1
  group.imr_interface.s_addr = htonl(INADDR_ANY);
  const unsigned char loop = 1;
  const char probe[] = "hmr-multicast-probe";
  char got[sizeof probe] = {};
  pollfd fd{rx, POLLIN, 0};
  if (rx < 0 || tx < 0 || bind(rx, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
      getsockname(rx, reinterpret_cast<sockaddr*>(&addr), &len) != 0)
    why = std::string("no UDP socket: ") + std::strerror(errno);
  else if (setsockopt(rx, IPPROTO_IP, IP_ADD_MEMBERSHIP, &group, sizeof group) != 0)
    why = std::string("cannot join 239.255.0.1: ") + std::strerror(errno);
  else if (setsockopt(tx, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop) != 0)
    why = std::string("no multicast loopback: ") + std::strerror(errno);
  else {
    addr.sin_addr = group.imr_multiaddr;
    if (sendto(tx, probe, sizeof probe, 0, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0)
      why = std::string("cannot send to 239.255.0.1: ") + std::strerror(errno);
    else if (poll(&fd, 1, 2000) != 1 || recv(rx, got, sizeof got, 0) != static_cast<ssize_t>(sizeof probe) ||
             std::memcmp(got, probe, sizeof probe) != 0)
      why = "a datagram sent to 239.255.0.1 did not come back within 2 s";
  }
  if (rx >= 0) close(rx);
  if (tx >= 0) close(tx);
  return why;
}

}  // namespace hmr::test
