#!/bin/sh
# Entrypoint of the hmr-fleet/fleet image: the command picks the process
#   docker run hmr-fleet/fleet robot_agent --robot R0_3
# and what every process of one fleet must agree on comes from the environment, as the systemd
# units read it from hmr-fleet.env (docs/deployment.md):
#   HMR_FLEET             fleet file (default: the image's fleet-er-ua.json)
#   HMR_ROBOTS_PER_CLASS  N > 0: only the first N robots of each class, as a reduced copy of
#                         HMR_FLEET (what `hmr_fleet --robots-per-class N` gives every process:
#                         agents count the robots of each class to pick auctioneers)
#   HMR_MAP               map file (default: the image's hospital.map)
#   HMR_DOMAIN            DDS domain id (default 0); CYCLONEDDS_URI selects the discovery config
#   HMR_TLS_DIR           request_server serves HTTPS with DIR/server.crt and server.key, made on
#                         its first start with a bench CA (DIR/ca.crt) when missing; hmr_load
#                         checks the server against DIR/ca.crt (docs/security.md)
#   HMR_DDS_SECURITY_DIR  sim_world, request_server and robot_agent join DDS with DDS Security,
#                         with the fleet's credentials in DIR, made by the first entrypoint to
#                         find none (make-fleet-credentials.sh; DIR is a volume they share)
#   HMR_DDS_INSECURE      1: they join with plain DDS instead (--insecure)
# sim_world, request_server and robot_agent get `--fleet F --map M --domain D`, hmr_load
# `--fleet F --map M`, before the command's own arguments (a later option wins). Any other
# command runs as given.
set -eu
share=/usr/local/share/hmr-fleet
fleet=${HMR_FLEET:-$share/config/fleet-er-ua.json}
map=${HMR_MAP:-$share/maps/hospital.map}
domain=${HMR_DOMAIN:-0}
n=${HMR_ROBOTS_PER_CLASS:-0}

if [ "$n" -gt 0 ] 2>/dev/null; then
  reduced=/tmp/hmr-fleet-$n.json
  # Each class's "robots": count becomes min(count, N); the rest of the file is kept as it is.
  awk -v n="$n" '{
    if (match($0, /"robots": *[0-9]+/)) {
      v = substr($0, RSTART, RLENGTH); sub(/.*: */, "", v)
      if (v + 0 > n + 0) $0 = substr($0, 1, RSTART - 1) "\"robots\": " n substr($0, RSTART + RLENGTH)
    }
    print
  }' "$fleet" > "$reduced"
  fleet=$reduced
elif [ "$n" != 0 ]; then
  echo "entrypoint: HMR_ROBOTS_PER_CLASS must be a number, not '$n'" >&2
  exit 2
fi

# How the fleet's processes join the domain: `--insecure`, `--dds-security DIR`, or nothing when
# neither is set (the process then says what it needs). The credentials are made once per
# volume: the first container to take the lock makes them, the others wait for it.
dds_join() {
  if [ "${HMR_DDS_INSECURE:-0}" = 1 ]; then echo --insecure; return; fi
  dir=${HMR_DDS_SECURITY_DIR:-}
  [ -n "$dir" ] || return 0
  (
    flock 9
    [ -s "$dir/governance.p7s" ] || $share/dds-security/make-fleet-credentials.sh --fleet "$fleet" --out "$dir" >&2
  ) 9> "$dir/.lock"
  echo "--dds-security $dir"
}

[ $# -gt 0 ] || set -- bash
cmd=$1
shift
tls=${HMR_TLS_DIR:-}
case $cmd in
  request_server)
    if [ -n "$tls" ] && [ "${1:-}" != token ]; then
      [ -s "$tls/server.crt" ] || /usr/local/share/hmr-fleet/make-bench-certs.sh --out "$tls" \
        --dns "$(hostname)" --dns request-server --dns localhost --ip 127.0.0.1 >&2
      set -- --tls-cert "$tls/server.crt" --tls-key "$tls/server.key" "$@"
    fi
    [ "${1:-}" = token ] && exec "$cmd" "$@"
    join=$(dds_join)
    # shellcheck disable=SC2086  # $join is zero to two words
    exec "$cmd" --fleet "$fleet" --map "$map" --domain "$domain" $join "$@" ;;
  sim_world|robot_agent)
    join=$(dds_join)
    # shellcheck disable=SC2086
    exec "$cmd" --fleet "$fleet" --map "$map" --domain "$domain" $join "$@" ;;
  hmr_load)
    [ -n "$tls" ] && set -- --ca-cert "$tls/ca.crt" "$@"
    exec "$cmd" --fleet "$fleet" --map "$map" "$@" ;;
  *) exec "$cmd" "$@" ;;
esac
