#!/usr/bin/env bash
# Installs every build and test dependency of hmr-fleet from Debian's packages.
#   install-deps.sh [--build-only]   (--build-only: what building needs, without the tools that
#                                     only tests drive, e.g. for a container image's build stage)
set -euo pipefail
build_only=false
case "${1:-}" in
  "") ;;
  --build-only) build_only=true ;;
  *) echo "usage: $0 [--build-only]" >&2; exit 2 ;;
esac
packages=(
  cmake g++ make pkg-config git
  cyclonedds-dev cyclonedds-tools     # DDS middleware and its IDL compiler (idlc)
  libeigen3-dev liboctomap-dev        # kinematics and the 3-D static map
  nlohmann-json3-dev libcpp-httplib-dev libyaml-cpp-dev libsqlite3-dev
  libssl-dev openssl                  # API tokens' hashes and random secrets (libcrypto); TLS
  libgtest-dev libgmock-dev
  clang libclang-rt-14-dev           # libFuzzer and its sanitizers: the fuzz targets (tests/fuzz)
  libcairo2-dev fonts-dejavu-core    # hmr_report's PNG figures: drawing, and the font of their text
  iproute2                           # ip netns and bridges: the network-partition test (tests/faults)
)
test_tools=(
  prometheus                         # promtool: the /metrics test checks a live scrape with it
  chromium                           # headless, drives the dashboard in its browser test
  python3 python3-jsonschema         # the API contract test checks answers against docs/openapi.json
)
$build_only || packages+=("${test_tools[@]}")
as_root=()
[[ $(id -u) -eq 0 ]] || as_root=(sudo)
export DEBIAN_FRONTEND=noninteractive
"${as_root[@]}" apt-get update
"${as_root[@]}" apt-get install -y --no-install-recommends "${packages[@]}"
