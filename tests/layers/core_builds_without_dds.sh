#!/usr/bin/env bash
# Builds the allocation core alone (tests/layers/core_alone) with Cyclone DDS unfindable and every
# Cyclone header shadowed by one that fails to compile, then checks that a program on the core
# links no DDS library and runs. Usage: core_builds_without_dds.sh SOURCE_DIR WORK_DIR DATA_DIR
set -euo pipefail
src=$1 work=$2 data=$3
rm -rf "$work" && mkdir -p "$work/poison"
# Every header Cyclone installs, by the name an #include would use, turned into an #error.
cyclone_include=$(dirname "$(echo '#include <dds/dds.h>' | g++ -x c++ -M - | tr ' \\' '\n\n' | grep '/dds/dds\.h$' | head -1)")/..
count=0
while IFS= read -r header; do
  rel=${header#"$cyclone_include"/}
  mkdir -p "$work/poison/$(dirname "$rel")"
  echo "#error \"the core includes Cyclone DDS ($rel)\"" > "$work/poison/$rel"
  count=$((count + 1))
done < <(find "$cyclone_include/dds" -name '*.h')
echo "shadowed $count Cyclone DDS headers"
cmake -S "$src/tests/layers/core_alone" -B "$work/build" -DHMR_SOURCE_DIR="$src" -DHMR_POISON_DIR="$work/poison" \
      -DCMAKE_DISABLE_FIND_PACKAGE_CycloneDDS=ON -DCMAKE_BUILD_TYPE=Release > "$work/configure.log"
cmake --build "$work/build" -j2 > "$work/build.log" || { cat "$work/build.log"; exit 1; }
needed=$(readelf -d "$work/build/core_user" | grep NEEDED)
if grep -qi 'dds' <<< "$needed"; then echo "core_user links DDS:"; echo "$needed"; exit 1; fi
"$work/build/core_user" "$data/maps/hospital.map" "$data/config/fleet-er-ua.json"
echo "the core builds without Cyclone DDS and links no DDS library"
