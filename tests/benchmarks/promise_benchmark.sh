#!/usr/bin/env bash
# hmr_promise_benchmark: does the live fleet keep the allocator's promise? Runs README command 1's
# scenario (hmr_fleet: 80 agents, 120 requests) for each fleet and seed, one fleet at a time, and
# prints a table of the live fleet against the in-process allocator (hmr-odta, ideal execution)
# on the same requests and against the in-process prediction on the fitted floor model (when the
# fleet has one: deploy/config/floor-<fleet>.json), with the world's effective real-time factor
# and the trace check of each run (docs/performance.md, "The allocator's promise").
set -euo pipefail

bin=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
trap 'echo "hmr_promise_benchmark: interrupted" >&2; exit 130' INT TERM  # hmr_fleet stops its own processes
fleets="er-ua ur-ua" seeds="1 2 3 4 5" deadlines="E-10E" rtf=20 repeat=1 out="hmr-promise-run" allocator="hmr-odta"
usage() {
  cat <<EOF
Usage: hmr_promise_benchmark [options]
Plays README command 1's scenario on the live fleet for each fleet and seed, one fleet at a time,
and prints the live outcome beside the in-process allocator's (ideal execution) on the same
requests: completed, rejected, total penalty, hard requests delivered late, the world's
effective real-time factor and the trace check; and, for a fleet with a floor model
(deploy/config/floor-<fleet>.json, hmr_fit_floor), the in-process prediction on it. A run
takes 2-4 minutes on 2 cores.

Options:
  --fleets "A B"      fleet files deploy/config/fleet-<name>.json (default: "$fleets")
  --seeds "1 2"       seeds of the generated requests (default: "$seeds")
  --deadlines D       E, 2E, 5E-10E or E-10E (default: $deadlines)
  --rtf X             real-time factor asked of the world (default: $rtf)
  --repeat N          run each fleet and seed N times: the live fleet's spread (default: $repeat)
  --allocator A       the agents' allocator, hmr-odta or hmr-odta+ (default: $allocator); the
                      in-process column is hmr-odta's either way
  --out DIR           run folders and the table go here (default: $out)
  --help              this text
EOF
}
while [[ $# -gt 0 ]]; do
  case "$1" in
    --fleets) fleets="$2"; shift 2 ;;
    --seeds) seeds="$2"; shift 2 ;;
    --deadlines) deadlines="$2"; shift 2 ;;
    --rtf) rtf="$2"; shift 2 ;;
    --repeat) repeat="$2"; shift 2 ;;
    --allocator) allocator="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --help|-h) usage; exit 0 ;;
    *) echo "hmr_promise_benchmark: unknown option '$1' (--help lists them)" >&2; exit 2 ;;
  esac
done
[[ "$deadlines" =~ ^(E|2E|5E-10E|E-10E)$ ]] || { echo "hmr_promise_benchmark: --deadlines must be E, 2E, 5E-10E or E-10E" >&2; exit 2; }
[[ "$allocator" =~ ^hmr-odta\+?$ ]] || { echo "hmr_promise_benchmark: --allocator must be hmr-odta or hmr-odta+" >&2; exit 2; }
[[ "$repeat" =~ ^[1-9][0-9]*$ ]] || { echo "hmr_promise_benchmark: --repeat must be a positive integer" >&2; exit 2; }
# The fleet files next to hmr_fleet's default one.
data=$("$bin/hmr_fleet" --help | grep -o 'default: [^)]*/config/fleet-er-ua.json' | head -1 | sed 's/^default: //; s#/config/fleet-er-ua.json$##')
mkdir -p "$out"
table="$out/promise-$allocator-$deadlines-x$rtf.md"
header="| fleet | seed | run | live completed / rejected | live total penalty | live hard late | in process completed / rejected | in process total penalty | gap | floor model completed / rejected | floor model total penalty | live - floor model | world x | trace |"
echo "$header" | tee "$table"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|" | tee -a "$table"
failed=0
# Item 5 of issue 13: the floor model's prediction within 3 requests of each run, its total
# penalty over the runs within 25 %.
predicted=0 within=0 live_penalty=0 floor_penalty=0
for fleet in $fleets; do
  fleet_file="$data/config/fleet-$fleet.json"
  [[ -f "$fleet_file" ]] || { echo "hmr_promise_benchmark: no fleet file $fleet_file" >&2; exit 2; }
  for seed in $seeds; do
    for run in $(seq 1 "$repeat"); do
      dir="$out/$fleet-$deadlines-seed$seed-x$rtf-run$run"
      rm -rf "$dir"
      echo "  running $fleet seed $seed ($deadlines, x$rtf, run $run of $repeat): $dir" >&2
      if ! "$bin/hmr_fleet" --insecure --allocator "$allocator" --fleet "$fleet_file" --seed "$seed" --deadlines "$deadlines" --rtf "$rtf" \
           --run-dir "$dir" > "$dir.out" 2>&1; then
        failed=$((failed + 1))
        echo "  hmr_fleet failed (see $dir.out)" >&2
      fi
      # The outcome table's rows: what completed rejected unresolved total "s" mean "s" hard_late.
      live=$(awk '$1 == "live" && $2 == "fleet" {print $4, $5, $7, $11}' "$dir.out")
      ideal=$(awk '$1 == "in" && $2 == "process" {print $4, $5, $7}' "$dir.out")
      floor=$(awk '$1 == "floor" && $2 == "model" {print $4, $5, $7}' "$dir.out")
      clock=$(sed -n 's/.*fleet clock: .*, x\([0-9.]*\) of the x.*/\1/p' "$dir.out")
      trace=$(sed -n 's/.*trace: [0-9]* records checked, \([0-9]*\) violations.*/\1 violations/p' "$dir.out")
      read -r lc lr lp lh <<< "${live:-- - - -}"
      read -r ic ir ip <<< "${ideal:-- - -}"
      read -r fc fr fp <<< "${floor:-- - -}"
      gap="-" floor_gap="-"
      [[ "$lc" =~ ^[0-9]+$ && "$ic" =~ ^[0-9]+$ ]] && gap=$((lc - ic))
      if [[ "$lc" =~ ^[0-9]+$ && "$fc" =~ ^[0-9]+$ ]]; then
        floor_gap=$((lc - fc))
        predicted=$((predicted + 1))
        (( floor_gap >= -3 && floor_gap <= 3 )) && within=$((within + 1))
        live_penalty=$(awk -v a="$live_penalty" -v b="$lp" 'BEGIN {print a + b}')
        floor_penalty=$(awk -v a="$floor_penalty" -v b="$fp" 'BEGIN {print a + b}')
      fi
      echo "| $fleet | $seed | $run | $lc / $lr | $lp s | $lh | $ic / $ir | $ip s | $gap | $fc / $fr | $fp s | $floor_gap | ${clock:--} | ${trace:-not checked} |" | tee -a "$table"
    done
  done
done
if (( predicted > 0 )); then
  summary=$(awk -v n="$predicted" -v w="$within" -v l="$live_penalty" -v f="$floor_penalty" 'BEGIN {
    printf "floor model: completed within 3 of the live fleet in %d of %d runs; total penalty %.1f s predicted, %.1f s live (%+.0f %%)", w, n, f, l, l > 0 ? 100 * (f - l) / l : 0 }')
  echo | tee -a "$table"
  echo "$summary" | tee -a "$table"
fi
echo "table: $table" >&2
exit $((failed > 0))
