#!/usr/bin/env bash
# A network that a test can split in two and heal, of Linux network namespaces (root only):
#
#   split_network.sh up PREFIX WORLD NODE...   a namespace PREFIX-<name> per node (a process joins
#                                              one with nsenter --net=/run/netns/PREFIX-<name>), each on one
#                                              link (eth0, 10.77.0.x/24, multicast routed)
#   split_network.sh split PREFIX NODE...      the named nodes on one side, the others on the other
#   split_network.sh heal PREFIX               one network again
#   split_network.sh down PREFIX               every namespace of PREFIX removed
#
# Bridges in a namespace of their own (PREFIX-hub), so nothing of the host's network or
# firewall is touched: every node's link ends on bridge A, or B once split off; A and B meet
# only through bridge W, where WORLD's link ends. Splitting isolates W's ports to A and B from
# each other (a bridge forwards between isolated ports never), so both sides still reach WORLD:
# the simulated world stands for physics, which a network partition does not split.
# Inside a namespace by nsenter, which enters its network alone: `ip -n` and `ip netns exec` also
# remount / in a mount namespace of their own, which fails in a chroot (no mount at its /).
set -euo pipefail
cmd=${1:?usage: split_network.sh up|split|heal|down PREFIX ...}
P=${2:?a namespace prefix}
shift 2
hub="$P-hub"
in_ns() { local ns=$1; shift; nsenter --net="/run/netns/$ns" "$@"; }
in_hub() { in_ns "$hub" ip "$@"; }
node_link() {  # NAME IP BRIDGE
  ip netns add "$P-$1"
  in_ns "$P-$1" ip link set lo up
  in_ns "$P-$1" ip link add eth0 type veth peer name "p-$1" netns "$hub"
  in_ns "$P-$1" ip addr add "$2/24" dev eth0
  in_ns "$P-$1" ip link set eth0 up
  in_ns "$P-$1" ip route add 224.0.0.0/4 dev eth0
  in_hub link set "p-$1" master "$3" up
}
case $cmd in
  up)
    ip netns add "$hub"
    in_hub link set lo up
    for b in brA brB brW; do
      in_hub link add "$b" type bridge mcast_snooping 0
      in_hub link set "$b" up
    done
    for side in A B; do
      in_hub link add "w-$side" type veth peer name "t-$side"
      in_hub link set "w-$side" master brW up
      in_hub link set "t-$side" master "br$side" up
    done
    world=${1:?the world node}
    shift
    node_link "$world" 10.77.0.1 brW
    i=2
    for n in "$@"; do
      node_link "$n" "10.77.0.$i" brA
      i=$((i + 1))
    done ;;
  split)
    for n in "$@"; do in_hub link set "p-$n" master brB; done
    for side in A B; do in_ns "$hub" bridge link set dev "w-$side" isolated on; done ;;
  heal)
    for side in A B; do in_ns "$hub" bridge link set dev "w-$side" isolated off; done ;;
  down)
    for ns in $(ip netns list | awk '{print $1}' | grep "^$P-" || true); do ip netns del "$ns"; done ;;
  *) echo "split_network.sh: unknown command '$cmd' (up, split, heal, down)" >&2; exit 2 ;;
esac
