#!/usr/bin/env bash
# `cmake --install` into a scratch root gives a working deployment: every binary a systemd unit
# starts is there, the env file's fleet, map and Cyclone DDS config exist, and the installed
# executables load the installed fleet and map; the documents the units name are installed. Usage: install_test.sh BUILD_DIR SCRATCH_DIR
set -euo pipefail
build=$1 root=$2
rm -rf "$root"
DESTDIR="$root" cmake --install "$build" --prefix /usr/local > /dev/null
units=$root/usr/local/lib/systemd/system
env_file=$root/usr/local/share/hmr-fleet/hmr-fleet.env
fail() { echo "install test: $*" >&2; exit 1; }
for unit in hmr-robot-agent@.service hmr-request-server.service hmr-sim-world.service hmr-fleet.target; do
  [[ -f $units/$unit ]] || fail "unit $unit not installed"
done
for unit in "$units"/*.service; do
  exe=$(sed -n 's/^ExecStart=\([^ ]*\).*/\1/p' "$unit")
  [[ -n $exe && -x $root$exe ]] || fail "$(basename "$unit") starts '$exe', which is not installed"
  grep -q '^EnvironmentFile=/etc/hmr-fleet/hmr-fleet.env$' "$unit" || fail "$(basename "$unit") reads no env file"
  # Ready means ready, and a hung process is restarted (the processes notify: service_manager.hpp).
  for line in Type=notify NotifyAccess=main 'WatchdogSec=[0-9]+' 'TimeoutStartSec=[0-9]+' Restart=on-failure; do
    grep -Eq "^$line\$" "$unit" || fail "$(basename "$unit") has no $line"
  done
  docs=$(sed -n 's/^Documentation=//p' "$unit")
  [[ -n $docs ]] || fail "$(basename "$unit") names no documentation"
  for doc in $docs; do
    [[ $doc == file://* && -f $root${doc#file://} ]] || fail "$(basename "$unit") documents itself with '$doc', which is not installed"
  done
done
web_root=$(sed -n 's/^ExecStart=.* --web-root \([^ ]*\).*/\1/p' "$units/hmr-request-server.service")
[[ -n $web_root && -f $root$web_root/index.html ]] || fail "the server's unit serves the dashboard from '$web_root', which is not installed"
# shellcheck disable=SC1090
source "$env_file"
for f in "$HMR_FLEET" "$HMR_MAP" "${CYCLONEDDS_URI#file://}"; do
  [[ -f $root$f ]] || fail "the env file names $f, which is not installed"
done
"$root/usr/local/bin/hmr_map" "$root$HMR_MAP" | grep -q "3 docks" || fail "installed hmr_map cannot read the installed map"
"$root/usr/local/bin/hmr_sim" --fleet "$root$HMR_FLEET" --map "$root$HMR_MAP" --requests 5 > /dev/null ||
  fail "installed hmr_sim cannot run the installed fleet"
# Read whole: grep -q leaves at the first match, and a --help longer than a pipe's first write
# (4 KiB of stdio buffer) then dies of SIGPIPE, which pipefail takes as a failure.
[[ $("$root/usr/local/bin/robot_agent" --help) == *--robot* ]] || fail "installed robot_agent does not run"
echo "install test: $(find "$root" -type f | wc -l) files installed, units and env file consistent"
