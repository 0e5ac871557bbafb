#!/usr/bin/env bash
# Docker compose integration test of the whole fleet: builds the images if needed (the base image
# from Debian's packages, then hmr-fleet/fleet), brings up the compose fleet (the simulated world,
# the request server, 2 robot agents per class), waits for the server's /healthz and for every
# robot to report, plays generated requests with hmr_load in a container on the fleet's network,
# and checks that every request ended completed or rejected (at least one completed), that no
# container exited and that no log shows a crash. The fleet is always taken down (down -v).
# Not part of ctest: it needs a Docker engine and docker-compose. As root, from anywhere:
#   deploy/compose/integration-test.sh [--robots-per-class N] [--requests N] [--port P] [--keep-logs DIR]
# Environment: HMR_DOMAIN (DDS domain in the containers, default 90), HMR_RTF (default 10).
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
per_class=2 requests=10 port=18990 logs_dir=
while [[ $# -gt 0 ]]; do
  case $1 in
    --robots-per-class) per_class=${2:?}; shift 2 ;;
    --requests) requests=${2:?}; shift 2 ;;
    --port) port=${2:?}; shift 2 ;;
    --keep-logs) logs_dir=${2:?}; shift 2 ;;
    -h|--help) sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "integration-test.sh: unknown argument '$1' (--help)" >&2; exit 2 ;;
  esac
done

SECONDS=0
step() { printf '[%4ds] %s\n' "$SECONDS" "$*"; }
fail() { printf '[%4ds] FAIL: %s\n' "$SECONDS" "$*" >&2; exit 1; }

command -v docker >/dev/null || fail "no docker"
if docker compose version >/dev/null 2>&1; then compose_cmd=(docker compose)
elif command -v docker-compose >/dev/null; then compose_cmd=(docker-compose)
else fail "neither 'docker compose' nor docker-compose"; fi
command -v curl >/dev/null || fail "no curl (the test asks the server's HTTP API from the host)"

work=$(mktemp -d /tmp/hmr-compose-test.XXXXXX)
project=hmr-fleet-it
compose_file=$repo/deploy/compose/docker-compose.yml
if [[ $per_class != 2 ]]; then
  compose_file=$work/docker-compose.yml
  "$repo/deploy/compose/generate.sh" --robots-per-class "$per_class" > "$compose_file"
fi
export HMR_HTTP_HOST=127.0.0.1 HMR_HTTP_PORT=$port HMR_DOMAIN=${HMR_DOMAIN:-90} HMR_RTF=${HMR_RTF:-10}
compose() { "${compose_cmd[@]}" -f "$compose_file" -p "$project" "$@"; }
server=https://127.0.0.1:$port  # the bench certificate the server's entrypoint made names 127.0.0.1
robots=$(grep -c '^  agent-' "$compose_file")

up=0
cleanup() {
  local rc=$?
  if [[ $up -eq 1 ]]; then
    compose logs --no-color > "$work/compose.log" 2>&1 || true
    if [[ $rc -ne 0 ]]; then
      echo "---- last lines of docker-compose logs (all of it in $work/compose.log) ----" >&2
      tail -n 40 "$work/compose.log" >&2
    fi
    step "docker-compose down -v"
    compose down -v --remove-orphans > "$work/down.log" 2>&1 || echo "docker-compose down failed: $work/down.log" >&2
  fi
  if [[ -n $logs_dir ]]; then mkdir -p "$logs_dir" && cp "$work"/*.log "$logs_dir"/ 2>/dev/null || true; fi
  if [[ $rc -eq 0 ]]; then
    rm -rf "$work"
    step "PASS ($robots robots, $requests requests) in ${SECONDS}s"
  else
    printf '[%4ds] integration test FAILED (logs in %s)\n' "$SECONDS" "$work" >&2
  fi
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# Fails unless every container of the fleet runs (none exited or restarted).
all_running() {
  local id name status code restarts
  for id in $(compose ps -q); do
    read -r name status code restarts <<< "$(docker inspect -f '{{.Name}} {{.State.Status}} {{.State.ExitCode}} {{.RestartCount}}' "$id")"
    [[ $status == running && $restarts -eq 0 ]] || fail "container ${name#/} is $status (exit code $code, $restarts restarts)"
  done
}

# Waits until the command succeeds, polling every second, for at most `limit` seconds; fails at
# once when a container of the fleet has exited.
wait_for() {
  local what=$1 limit=$2; shift 2
  local deadline=$((SECONDS + limit))
  until "$@"; do
    all_running
    ((SECONDS < deadline)) || fail "$what: not within ${limit}s"
    sleep 1
  done
}

step "base image hmr-fleet/bookworm-base"
"$repo/deploy/docker/make-base-image.sh" | sed 's/^/         /'
step "fleet image hmr-fleet/fleet (docker build; cached layers when nothing changed; log $work/build.log)"
build_start=$SECONDS
docker build -f "$repo/deploy/docker/Dockerfile" -t hmr-fleet/fleet "$repo" > "$work/build.log" 2>&1 ||
  { tail -n 30 "$work/build.log" >&2; fail "docker build failed (log $work/build.log)"; }
step "fleet image built in $((SECONDS - build_start))s ($(docker image inspect -f '{{.Size}}' hmr-fleet/fleet | awk '{printf "%.0f MB", $1/1e6}'))"

# A run killed before its trap may have left its fleet: start from nothing.
compose down -v --remove-orphans > /dev/null 2>&1 || true
step "docker-compose up: world at x$HMR_RTF, request server on $server, $robots robot agents, DDS domain $HMR_DOMAIN"
up=1
compose up -d > "$work/up.log" 2>&1 || { cat "$work/up.log" >&2; fail "docker-compose up failed"; }

# HTTPS: the server's entrypoint makes a bench CA and certificate in the tls volume on its first
# start; the host trusts that CA only.
bench_ca() { compose exec -T request-server cat /var/lib/hmr-fleet-tls/ca.crt > "$work/ca.crt" 2>/dev/null && [[ -s $work/ca.crt ]]; }
wait_for "the server's bench CA" 60 bench_ca
curl() { command curl --cacert "$work/ca.crt" "$@"; }
healthy() { curl -fsS --max-time 2 "$server/healthz" > "$work/healthz.json" 2>/dev/null; }
wait_for "request server /healthz" 60 healthy
[[ $(command curl -s -o /dev/null -w '%{http_code}' --max-time 5 "http://127.0.0.1:$port/healthz") == 000 ]] ||
  fail "the server answered plain HTTP on its published port"
step "request server healthy: $(cat "$work/healthz.json")"

# DDS Security: every fleet process runs with the credentials the first entrypoint made.
for service in sim-world request-server agent-r0-0; do
  joined=$(compose exec -T "$service" sh -c 'tr "\0" " " < /proc/1/cmdline' 2>/dev/null || true)
  [[ $joined == *"--dds-security /var/lib/hmr-fleet-dds"* ]] || fail "$service does not join DDS with DDS Security: $joined"
done
compose exec -T agent-r0-0 test -s /var/lib/hmr-fleet-dds/governance.p7s || fail "no signed governance in the dds-security volume"
step "every process joined DDS with DDS Security (credentials in the dds-security volume)"

# Credentials as an operator issues them: the server refuses the API without one.
[[ $(curl -s -o /dev/null -w '%{http_code}' --max-time 5 "$server/api/v1/robots") == 401 ]] ||
  fail "GET /api/v1/robots without a token was not refused with 401"
HMR_TOKEN=$(compose exec -T request-server request_server token add --tokens /var/lib/hmr-fleet/tokens.db \
  --role operator --name integration-test 2> "$work/token.log") || { cat "$work/token.log" >&2; fail "token add failed"; }
export HMR_TOKEN
step "issued an operator token (request_server token add in the server's container)"
auth=(-H "Authorization: Bearer $HMR_TOKEN")

reporting() {
  local seen
  seen=$(curl -fsS --max-time 2 "${auth[@]}" "$server/api/v1/robots" 2>/dev/null | grep -o '"robot":"R[0-9]*_[0-9]*"' | sort -u | wc -l)
  [[ $seen -ne ${last_seen:--1} ]] && step "robots reporting: $seen of $robots"
  last_seen=$seen
  [[ $seen -eq $robots ]]
}
wait_for "all $robots robots in GET /api/v1/robots" 120 reporting

step "hmr_load: $requests generated requests (container on the fleet's network; log $work/load.log)"
HMR_LOAD_REQUESTS=$requests compose run --rm load > "$work/load.log" 2>&1 ||
  { tail -n 15 "$work/load.log" >&2; fail "hmr_load failed"; }
tail -n 3 "$work/load.log" | sed 's/\r.*//; s/^/         /'

curl -fsS --max-time 5 "$server/healthz" > "$work/healthz.json" || fail "no /healthz after the run"
count() { sed -n "s/.*\"$1\":\([0-9]*\).*/\1/p" "$work/healthz.json"; }
total=$(count total) completed=$(count completed) rejected=$(count rejected)
step "outcome from /healthz: $total requests, $completed completed, $rejected rejected"
[[ $total -eq $requests ]] || fail "the server holds $total requests, $requests were played"
[[ $((completed + rejected)) -eq $total ]] || fail "$((total - completed - rejected)) requests neither completed nor rejected"
[[ $completed -ge 1 ]] || fail "no request completed"

# The operator's surface from the image's installed files: the dashboard, the metrics, the contract.
curl -fsS --max-time 5 "$server/" | grep -q '<canvas id="map"' || fail "GET / does not serve the dashboard"
curl -fsS --max-time 5 "${auth[@]}" "$server/metrics" > "$work/metrics.txt" || fail "no /metrics"
grep -q "^hmr_robots_alive $robots\$" "$work/metrics.txt" || fail "/metrics does not count $robots robots alive"
curl -fsS --max-time 5 "$server/api/v1/openapi.json" | grep -q '"openapi"' || fail "no /api/v1/openapi.json"
step "the dashboard at /, /metrics ($(grep -vc '^#' "$work/metrics.txt") samples) and /api/v1/openapi.json served"

# Every container still running (none crashed or exited), and no crash in any log.
all_running
compose logs --no-color > "$work/compose.log" 2>&1
crash='terminate called|Segmentation fault|core dumped|Aborted|double free|stack smashing|AddressSanitizer|cannot start|error while loading shared libraries'
if grep -Ei "$crash" "$work/compose.log" > "$work/crash.log"; then
  head -n 10 "$work/crash.log" >&2
  fail "a crash in docker-compose logs"
fi
step "$(compose ps -q | wc -l) containers running, no crash in $(wc -l < "$work/compose.log") log lines"
