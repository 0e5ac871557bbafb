#!/usr/bin/env bash
# The fleet's systemd units under a real systemd: a container with Debian's systemd as PID 1 and
# the fleet as `cmake --install` puts it (deploy/systemd/container/Dockerfile), units unchanged,
# with DDS Security credentials and a bench TLS certificate made in it as docs/deployment.md says.
# Checks that hmr-fleet.target brings up sim_world, request_server and 8 agents, each `active`
# only once ready (Type=notify); that a POST is awarded; that an agent killed with SIGKILL is
# restarted by systemd and wins a request again; that a hung one (SIGSTOP) is restarted by its
# watchdog; that a stopped agent exits cleanly; that the journal has the priorities and the
# ROBOT_ID field. Exits 77 (ctest: skipped) without Docker.
# Usage: container-test.sh BUILD_DIR [--keep-logs DIR]   (as root or a docker group member)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
build=${1:?usage: container-test.sh BUILD_DIR [--keep-logs DIR]}
build=$(cd "$build" && pwd)
keep_logs=
[[ ${2:-} == --keep-logs ]] && keep_logs=${3:?--keep-logs needs DIR}
image=hmr-fleet/systemd-test
container=hmr-systemd-test-$$
say() { echo "systemd test: [${SECONDS}s] $*"; }
fail() { echo "systemd test: FAIL: $*" >&2; exit 1; }
trap 'fail "line $LINENO: $BASH_COMMAND exited $?"' ERR

if ! command -v docker >/dev/null || ! docker info >/dev/null 2>&1; then
  say "SKIP: no Docker engine reachable here"
  exit 77
fi
SECONDS=0
"$repo/deploy/docker/make-base-image.sh"

# The image: the install of this build (executables, data, units) on systemd and the runtime packages.
context=$(mktemp -d /tmp/hmr-systemd-context.XXXXXX)
logs=$(mktemp -d /tmp/hmr-systemd-test.XXXXXX)
cleanup() {
  local rc=$?
  if docker inspect "$container" >/dev/null 2>&1; then
    docker exec "$container" journalctl --no-pager -o short-monotonic >"$logs/journal.txt" 2>&1 || true
    docker rm -f "$container" >/dev/null 2>&1 || true
  fi
  docker network rm "$container" >/dev/null 2>&1 || true
  rm -rf "$context"
  if [[ -n $keep_logs ]]; then mkdir -p "$keep_logs" && cp -r "$logs"/. "$keep_logs"/; fi
  if [[ $rc -ne 0 && $rc -ne 77 ]]; then
    [[ -f $logs/journal.txt ]] && tail -n 60 "$logs/journal.txt" >&2
    echo "systemd test: the journal is in $logs/journal.txt" >&2
  else
    rm -rf "$logs"
  fi
}
trap cleanup EXIT
for component in fleet systemd; do
  DESTDIR="$context/root" cmake --install "$build" --prefix /usr/local --component $component --strip >/dev/null
done
# Fixed times: the install rewrites what it strips, and docker build's cache of the COPY goes by
# the files' times too; so an unchanged build reuses the image.
find "$context/root" -exec touch -h -d @0 {} +
cp "$here/container/Dockerfile" "$context/"
t=$SECONDS
# Run by its id: another run may tag a build of its own meanwhile.
image_id=$(docker build -q -t "$image" "$context") || fail "docker build of $image"
say "image $image built in $((SECONDS - t)) s"

# What this machine's Docker allows for systemd as PID 1 (--privileged is refused here): its own
# tmpfs /run, and the cgroup hierarchy writable so that it can make the services' cgroups.
# A network of its own: the fleet's multicast discovery reaches no other container.
docker network create "$container" >/dev/null
docker run -d --name "$container" --network "$container" --hostname hmr-systemd-test --cap-add SYS_ADMIN \
  --tmpfs /run --tmpfs /run/lock -v /sys/fs/cgroup:/sys/fs/cgroup:rw "$image_id" >/dev/null
ct() { docker exec "$container" "$@"; }
# Polls the command (bash -c, in the container) every 0.5 s until it succeeds or `seconds` pass.
wait_for() {
  local seconds=$1 what=$2; shift 2
  local deadline=$((SECONDS + seconds))
  until ct bash -c "$*" >/dev/null 2>&1; do
    [[ $SECONDS -lt $deadline ]] || fail "$what: not within $seconds s"
    sleep 0.5
  done
}
wait_for 60 "systemd up in the container" \
  '[[ $(systemctl is-system-running 2>/dev/null) =~ ^(running|degraded)$ ]]'
missing=$(ct bash -c 'for exe in /usr/local/bin/*; do ldd "$exe" | sed -n "s|^|$exe: |; /not found/p"; done')
[[ -z $missing ]] || fail "libraries missing in the image: $missing"
say "systemd $(ct systemctl --version | sed -n '1s/systemd \([0-9]*\).*/\1/p') runs as PID 1 ($(ct cat /proc/1/comm))"

# The fleet as docs/deployment.md sets it up: the env file (8 robots: two of each class, on a DDS
# domain of its own), the server's bench certificate, the fleet's DDS Security credentials.
robots=(R0_0 R0_1 R1_0 R1_1 R2_0 R2_1 R3_0 R3_1)
ct bash -euo pipefail -c '
  share=/usr/local/share/hmr-fleet
  install -d /etc/hmr-fleet
  # Each class reduced to its first 2 robots, as hmr_fleet --robots-per-class 2 does.
  sed -E "s/\"robots\": *[0-9]+/\"robots\": 2/" $share/config/fleet-er-ua.json >/etc/hmr-fleet/fleet-8.json
  sed -e "s|^HMR_FLEET=.*|HMR_FLEET=/etc/hmr-fleet/fleet-8.json|" -e "s|^HMR_DOMAIN=.*|HMR_DOMAIN=91|" \
      -e "s|^HMR_HTTP_BIND=.*|HMR_HTTP_BIND=127.0.0.1|" $share/hmr-fleet.env >/etc/hmr-fleet/hmr-fleet.env
  $share/make-bench-certs.sh --out /etc/hmr-fleet/tls --ip 127.0.0.1 >/dev/null
  $share/dds-security/make-fleet-credentials.sh --fleet /etc/hmr-fleet/fleet-8.json --out /root/fleet-credentials >/dev/null
  install -d -m 700 /etc/hmr-fleet/dds-security
  install -m 644 /root/fleet-credentials/{identity_ca.pem,permissions_ca.pem,governance.p7s} /etc/hmr-fleet/dds-security/
  for who in request_server sim_world '"${robots[*]}"'; do
    install -d -m 700 /etc/hmr-fleet/dds-security/$who
    install -m 600 /root/fleet-credentials/$who/* /etc/hmr-fleet/dds-security/$who/
  done
  systemctl enable hmr-request-server.service hmr-sim-world.service \
    $(printf "hmr-robot-agent@%s.service " '"${robots[*]}"') 2>/dev/null
  systemctl daemon-reload'
units=(hmr-sim-world.service hmr-request-server.service)
for r in "${robots[@]}"; do units+=("hmr-robot-agent@$r.service"); done

# Up: `active` now means ready (the world's clock out; the server listening with its database;
# each agent with the clock and the whole fleet in view).
t=$SECONDS
ct systemctl start hmr-fleet.target
all_active="for u in ${units[*]}; do [[ \$(systemctl is-active \$u) == active ]] || exit 1; done"
wait_for 180 "all ${#units[@]} units active" "$all_active"
say "hmr-fleet.target: world, server and ${#robots[@]} agents active (ready) $((SECONDS - t)) s after the start"
# (WatchdogUSec is the running service's: infinity before it starts.)
for u in "${units[@]}"; do
  show=$(ct systemctl show -p Type -p NotifyAccess -p WatchdogUSec "$u" | sort | tr '\n' ' ')
  [[ $show == "NotifyAccess=main Type=notify WatchdogUSec=30s " ]] || fail "$u: $show"
done
for r in "${robots[@]}"; do
  status=$(ct systemctl show -P StatusText "hmr-robot-agent@$r.service")
  [[ $status == "in the fleet: 8 robots alive"* ]] || fail "agent $r is active with status '$status'"
done
say "agent status: '$(ct systemctl show -P StatusText hmr-robot-agent@R0_0.service)'"
say "server status: '$(ct systemctl show -P StatusText hmr-request-server.service)'"
say "world status: '$(ct systemctl show -P StatusText hmr-sim-world.service)'"

# An operator's token, issued as docs/deployment.md says, and a request.
token=$(ct request_server token add --tokens /var/lib/hmr-fleet/tokens.db --role operator --name systemd-test 2>/dev/null)
api() { ct curl -sS --fail-with-body --cacert /etc/hmr-fleet/tls/ca.crt -H "Authorization: Bearer $token" "$@"; }
# Posts a request; prints its id.
post() {
  api -X POST https://127.0.0.1:8080/api/v1/requests -H 'Content-Type: application/json' -d "$1" |
    sed -n 's/.*"id": *\([0-9]*\).*/\1/p'
}
# Waits until request $1 is in progress or completed, and prints the robot that holds it.
awarded_to() {
  local id=$1 deadline=$((SECONDS + 90)) body
  while true; do
    body=$(api "https://127.0.0.1:8080/api/v1/requests/$id")
    if [[ $body =~ \"status\":\ *\"(in_progress|completed)\" ]]; then
      sed -n 's/.*"robot": *"\([A-Z0-9_]*\)".*/\1/p' <<<"$body"
      return 0
    fi
    [[ $SECONDS -lt $deadline ]] || fail "request $id not awarded within 90 s: $body"
    sleep 0.5
  done
}
# The operator's surface from the installed files: the dashboard at /, the metrics.
api https://127.0.0.1:8080/ | grep -q '<canvas id="map"' || fail "GET / does not serve the installed dashboard"
api https://127.0.0.1:8080/metrics | grep -q '^hmr_robots_alive 8$' || fail "/metrics does not count 8 robots alive"
say "the dashboard at / and /metrics (8 robots alive) served"
id=$(post '{"pickup": "Pharmacy", "dropoff": "ICU", "type": "T1", "demand_kg": 5, "deadline": 3600, "constraint": "soft"}')
[[ -n $id ]] || fail "POST /api/v1/requests gave no id"
robot=$(awarded_to "$id")
say "request $id (T1) awarded to $robot"

# A stopped agent exits cleanly (SIGTERM: STOPPING=1, exit 0): inactive, Result=success.
ct systemctl stop hmr-robot-agent@R0_1.service
show=$(ct systemctl show -p ActiveState -p Result -p ExecMainCode -p ExecMainStatus hmr-robot-agent@R0_1.service | sort | tr '\n' ' ')
[[ $show == "ActiveState=inactive ExecMainCode=1 ExecMainStatus=0 Result=success " ]] ||
  fail "stopped agent R0_1: $show"
say "systemctl stop hmr-robot-agent@R0_1: $show"

# kill -9 of R0_0's main process: systemd restarts it (Restart=on-failure), and it is ready again.
old_pid=$(ct systemctl show -P MainPID hmr-robot-agent@R0_0.service)
ct bash -c "kill -9 $old_pid"  # bash's kill: the image has no procps
wait_for 60 "R0_0 restarted and ready" \
  "[[ \$(systemctl show -P NRestarts hmr-robot-agent@R0_0.service) == 1 &&
      \$(systemctl show -P MainPID hmr-robot-agent@R0_0.service) != $old_pid &&
      \$(systemctl is-active hmr-robot-agent@R0_0.service) == active ]]"
new_pid=$(ct systemctl show -P MainPID hmr-robot-agent@R0_0.service)
say "kill -9 of R0_0 (pid $old_pid): restarted by systemd as pid $new_pid, active (ready) again," \
    "'$(ct systemctl show -P StatusText hmr-robot-agent@R0_0.service)'"
# T2 is served by class 0 only, and R0_1 is stopped: only the restarted R0_0 can win it.
id=$(post '{"pickup": "Pharmacy", "dropoff": "ICU", "type": "T2", "demand_kg": 5, "deadline": 3600, "constraint": "soft"}')
robot=$(awarded_to "$id")
[[ $robot == R0_0 ]] || fail "request $id (T2) went to '$robot', not the restarted R0_0"
say "request $id (T2, class 0 only) awarded to the restarted R0_0"

# A hung agent (SIGSTOP: its loop sends no WATCHDOG=1) is killed by the watchdog after 30 s
# (SIGABRT, which a stopped process takes only with the SIGKILL TimeoutAbortSec= later) and restarted.
t=$SECONDS
old_pid=$(ct systemctl show -P MainPID hmr-robot-agent@R1_0.service)
ct bash -c "kill -STOP $old_pid"
wait_for 120 "R1_0 restarted after its watchdog and ready" \
  "[[ \$(systemctl show -P NRestarts hmr-robot-agent@R1_0.service) == 1 &&
      \$(systemctl show -P MainPID hmr-robot-agent@R1_0.service) != $old_pid &&
      \$(systemctl is-active hmr-robot-agent@R1_0.service) == active ]]"
ct journalctl -u hmr-robot-agent@R1_0.service --no-pager -o cat | grep -q "Watchdog timeout" ||
  fail "R1_0 was restarted, but not by its watchdog"
say "SIGSTOP of R1_0 (pid $old_pid): watchdog timeout, restarted as pid" \
    "$(ct systemctl show -P MainPID hmr-robot-agent@R1_0.service), ready again $((SECONDS - t)) s after the stop"

# Journald: priorities from the <N> prefixes, and the agents' ROBOT_ID field.
ct journalctl -u hmr-request-server.service -p warning --no-pager -o cat | grep -q "no live token" ||
  fail "the server's 'no live token' warning is not in the journal at priority warning"
ct journalctl ROBOT_ID=R0_0 --no-pager -o cat | grep -q "R0_0: up on domain 91" ||
  fail "no journal line with ROBOT_ID=R0_0"
say "journal: the server's warning at priority 4, the agent's lines with ROBOT_ID=R0_0"

# Stopping the target stops every unit of it cleanly (PartOf=; systemctl returns once the
# target's own job is done, before the services' stops are).
ct systemctl stop hmr-fleet.target
all_inactive="for u in ${units[*]}; do [[ \$(systemctl is-active \$u) == inactive ]] || exit 1; done"
wait_for 30 "all ${#units[@]} units inactive" "$all_inactive"
for u in "${units[@]}"; do
  show=$(ct systemctl show -p ActiveState -p Result "$u" | sort | tr '\n' ' ')
  [[ $show == "ActiveState=inactive Result=success " ]] || fail "after stopping hmr-fleet.target, $u: $show"
done
say "systemctl stop hmr-fleet.target: all ${#units[@]} units inactive, Result=success"
say "PASS in $SECONDS s"
