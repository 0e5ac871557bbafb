#!/usr/bin/env bash
# hmr_soak_benchmark: the live fleet over two simulated hours (issue 14, item 8). Runs hmr_fleet
# (80 agents, README command 1's settings) on a generated scenario long enough to keep requests
# coming the whole time, samples the resident memory of every agent, the request server and the
# world as it goes, and prints it as a table per 10 simulated minutes with the verdict: memory
# flat within 10 % from the end of the warm-up to the end, and nothing left unresolved.
set -euo pipefail

bin=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
hours=2 gap=10 rtf=20 seed=1 out="hmr-soak-run" domain=47 port=8087 sample_s=15 warmup_min=20 tolerance=10
usage() {
  cat <<USAGE
Usage: hmr_soak_benchmark [options]
Plays generated requests (gaps uniform in [0, --max-gap-s], E-10E deadlines) on the live 80-robot fleet
(plain DDS: hmr_fleet --insecure, as README command 1)
for the simulated hours asked, sampling the resident memory (VmRSS) of every robot_agent, the
request_server and sim_world every few seconds of wall time. Prints a progress line per sample,
then a table per 10 simulated minutes, and the verdict: the agents' median and the server's
memory at the end within --tolerance % of theirs at the end of the warm-up, and no request left
pending or in progress. Exits 1 when either fails. Two simulated hours take about 8 minutes
of wall time at x20 on 2 cores, plus the fleet's start.

Options:
  --hours H          simulated hours of requests (default: $hours)
  --max-gap-s S      gaps between requests uniform in [0, S] s: one every S/2 s (default: $gap,
                     README command 1's rate)
  --rtf X            real-time factor asked of the world (default: $rtf)
  --seed N           seed of the generated requests (default: $seed)
  --warmup-min M     simulated minutes before the reference sample (default: $warmup_min)
  --tolerance P      allowed memory growth after the warm-up, % (default: $tolerance)
  --sample-s S       wall seconds between samples (default: $sample_s)
  --domain N         DDS domain id (default: $domain)
  --port N           HTTP port of the request server (default: $port)
  --out DIR          the run folder: logs, samples (memory.csv), the table (default: $out)
  --help             this text
USAGE
}
while [[ $# -gt 0 ]]; do
  case "$1" in
    --hours) hours="$2"; shift 2 ;;
    --max-gap-s) gap="$2"; shift 2 ;;
    --rtf) rtf="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    --warmup-min) warmup_min="$2"; shift 2 ;;
    --tolerance) tolerance="$2"; shift 2 ;;
    --sample-s) sample_s="$2"; shift 2 ;;
    --domain) domain="$2"; shift 2 ;;
    --port) port="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --help|-h) usage; exit 0 ;;
    *) echo "hmr_soak_benchmark: unknown option '$1' (--help lists them)" >&2; exit 2 ;;
  esac
done
for n in "$hours" "$gap" "$rtf" "$warmup_min" "$tolerance" "$sample_s"; do
  [[ "$n" =~ ^[0-9]+([.][0-9]+)?$ ]] || { echo "hmr_soak_benchmark: '$n' is not a positive number" >&2; exit 2; }
done
[[ "$seed$domain$port" =~ ^[0-9]+$ ]] || { echo "hmr_soak_benchmark: --seed, --domain and --port take integers" >&2; exit 2; }
# One request every gap/2 s on average (uniform gaps in [0, gap]).
requests=$(awk -v h="$hours" -v g="$gap" 'BEGIN { printf "%d", h * 3600 / (g / 2) }')
mkdir -p "$out"
samples="$out/memory.csv"

# GET /healthz (it needs no token) over bash's own TCP: its body, or nothing.
health() {
  local reply
  exec 3<> "/dev/tcp/127.0.0.1/$port" 2> /dev/null || return 0
  printf 'GET /healthz HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n' >&3
  reply=$(timeout 5 cat <&3 || true)
  exec 3<&-
  printf '%s' "${reply#*$'\r\n\r\n'}"
}
field() { sed -n "s/.*\"$1\":\([0-9.]*\).*/\1/p" <<< "$2"; }  # a number of the health body
rss_mb() { awk '/^VmRSS:/ { printf "%.1f\n", $2 / 1024 }' "/proc/$1/status" 2> /dev/null || true; }
# The fleet's processes, by their domain (hmr_fleet gives every one of them --domain).
pids_of() { pgrep -f "/$1 .*--domain $domain( |\$)" || true; }

echo "hmr_soak_benchmark: $hours simulated hour(s), $requests requests (gaps up to $gap s), x$rtf, domain $domain, port $port; run folder $out"
"$bin/hmr_fleet" --insecure --requests "$requests" --max-gap-s "$gap" --seed "$seed" --rtf "$rtf" --domain "$domain" --port "$port" \
  --run-dir "$out/fleet" > "$out/hmr_fleet.out" 2>&1 &
fleet=$!
trap 'kill -INT $fleet 2> /dev/null; wait $fleet 2> /dev/null; echo "hmr_soak_benchmark: interrupted" >&2; exit 130' INT TERM
echo "wall_s,fleet_min,posted,pending,in_progress,completed,rejected,agents,agent_median_mb,agent_max_mb,server_mb,world_mb" > "$samples"
start=$(date +%s)
while kill -0 "$fleet" 2> /dev/null; do
  sleep "$sample_s"  # the sampling interval
  body=$(health)
  t=$(field time_s "$body")
  [[ -n "$t" ]] || continue
  mapfile -t agent_mb < <(for p in $(pids_of robot_agent); do rss_mb "$p"; done | sort -n)
  [[ ${#agent_mb[@]} -gt 0 ]] || continue
  server=$(for p in $(pids_of request_server); do rss_mb "$p"; done)
  world=$(for p in $(pids_of sim_world); do rss_mb "$p"; done)
  median=${agent_mb[$(( ${#agent_mb[@]} / 2 ))]}
  row="$(( $(date +%s) - start )),$(awk -v t="$t" 'BEGIN { printf "%.1f", t / 60 }'),$(field total "$body"),$(field pending "$body"),$(field in_progress "$body"),$(field completed "$body"),$(field rejected "$body"),${#agent_mb[@]},$median,${agent_mb[-1]},${server:-0},${world:-0}"
  echo "$row" >> "$samples"
  IFS=, read -r w m posted pending busy completed rejected n med max srv wld <<< "$row"
  printf '  %5s s wall  %6.1f min  posted %s  pending %s  in progress %s  completed %s  rejected %s  %s agents: median %s MB, max %s MB  server %s MB  world %s MB\n' \
    "$w" "$m" "$posted" "$pending" "$busy" "$completed" "$rejected" "$n" "$med" "$max" "$srv" "$wld"
done
wait "$fleet" && fleet_rc=0 || fleet_rc=$?
trap - INT TERM
tail -n 12 "$out/hmr_fleet.out"

table="$out/soak.md"
# What was left unresolved once hmr_load stopped waiting: its "live fleet" row (the server is gone
# by now, and the last sample may be from before the last outcomes).
unresolved=$(awk '$1 == "live" && $2 == "fleet" { print $6 }' "$out/hmr_fleet.out")
awk -F, -v warm="$warmup_min" -v tol="$tolerance" -v rc="$fleet_rc" -v table="$table" -v open="${unresolved:--1}" '
  NR == 1 { next }
  { minute = $2 + 0; bucket = int(minute / 10) * 10
    if (!(bucket in seen)) { order[++n] = bucket; seen[bucket] = 1 }
    last[bucket] = $0
    if (minute >= warm && ref == "") ref = $0
    end = $0 }
  END {
    if (n == 0) { print "hmr_soak_benchmark: no samples (see the run folder)"; exit 1 }
    print "| fleet time | posted | pending | in progress | completed | rejected | agent memory, median / max | server | world |" > table
    print "|---|---|---|---|---|---|---|---|---|" > table
    for (i = 1; i <= n; ++i) { split(last[order[i]], f, ",")
      printf "| %.0f min | %s | %s | %s | %s | %s | %.1f / %.1f MB | %.1f MB | %.1f MB |\n", f[2], f[3], f[4], f[5], f[6], f[7], f[9], f[10], f[11], f[12] > table }
    close(table)
    print ""
    while ((getline line < table) > 0) print line
    if (ref == "") { printf "hmr_soak_benchmark: the run ended before %s simulated minutes: no reference\n", warm; exit 1 }
    split(ref, r, ","); split(end, e, ",")
    agents = 100 * (e[9] / r[9] - 1); server = 100 * (e[11] / r[11] - 1)
    flat = agents <= tol && server <= tol
    printf "\nmemory from %.0f to %.0f simulated minutes: agents median %.1f -> %.1f MB (%+.1f %%), server %.1f -> %.1f MB (%+.1f %%): %s (within %s %%)\n",
      r[2], e[2], r[9], e[9], agents, r[11], e[11], server, flat ? "flat" : "GROWING", tol
    if (open < 0) printf "requests unresolved at the end: unknown (hmr_fleet printed no outcome); hmr_fleet exited %d\n", rc
    else printf "requests unresolved at the end: %d (%s); hmr_fleet exited %d\n", open, open == 0 ? "none" : "SOME LEFT", rc
    exit (flat && open == 0 && rc == 0) ? 0 : 1
  }' "$samples"
