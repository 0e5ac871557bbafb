#!/usr/bin/env bash
# The fuzz targets' short runs (ctest fuzz.short_runs): builds every libFuzzer target of
# tests/fuzz with clang in a build of its own (-DHMR_FUZZ=ON), then runs each for a bounded,
# seeded number of inputs from its corpus (tests/fuzz/corpus/NAME, read only; what it finds goes
# to BUILD/corpus/NAME). A crash fails the test and leaves the input in BUILD/artifacts/: fix the
# bug, then add the input to tests/fuzz/corpus/NAME, where fuzz.NAME.corpus replays it for good.
# Usage: short_runs.sh SOURCE_DIR BUILD_DIR   (HMR_FUZZ_RUNS: inputs per target, default 20000)
set -euo pipefail
src=${1:?SOURCE_DIR} build=${2:?BUILD_DIR}
runs=${HMR_FUZZ_RUNS:-20000}
command -v clang++ > /dev/null || { echo "short_runs.sh: no clang++ (deploy/install-deps.sh installs it)" >&2; exit 1; }
mapfile -t targets < <(sed -n 's/^set(HMR_FUZZ_TARGETS \(.*\))$/\1/p' "$src/tests/fuzz/CMakeLists.txt" | tr ' ' '\n')
[[ ${#targets[@]} -gt 0 ]] || { echo "short_runs.sh: no targets in tests/fuzz/CMakeLists.txt" >&2; exit 1; }
mkdir -p "$build"
echo "configuring the clang fuzz build in $build"
CC=clang CXX=clang++ cmake -S "$src" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHMR_FUZZ=ON -DBUILD_TESTING=OFF \
  > "$build/configure.log" 2>&1 || { tail -n 20 "$build/configure.log" >&2; exit 1; }
echo "building ${targets[*]/#/fuzz_}"
cmake --build "$build" -j2 --target "${targets[@]/#/fuzz_}" > "$build/build.log" 2>&1 ||
  { tail -n 30 "$build/build.log" >&2; exit 1; }
mkdir -p "$build/artifacts"
failed=0
for t in "${targets[@]}"; do
  mkdir -p "$build/corpus/$t"
  log=$build/fuzz_$t.log
  if "$build/bin/fuzz_$t" -runs="$runs" -seed=1 -max_len=4096 -timeout=10 -rss_limit_mb=2048 \
       -artifact_prefix="$build/artifacts/$t-" "$build/corpus/$t" "$src/tests/fuzz/corpus/$t" > "$log" 2>&1; then
    printf 'fuzz_%-14s %s\n' "$t" "$(grep -o 'DONE .*' "$log" | tail -n 1)"
  else
    printf 'fuzz_%-14s FAILED (log %s)\n' "$t" "$log" >&2
    grep -A 12 -m 1 'ERROR\|uncaught\|deadly' "$log" >&2 || tail -n 20 "$log" >&2
    failed=1
  fi
done
exit $failed
