#!/usr/bin/env bash
# Installs every build and test dependency of hmr-fleet from Debian's packages.
set -euo pipefail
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
  prometheus                         # promtool: the /metrics test checks a live scrape with it
  chromium                           # headless, drives the dashboard in its browser test
  python3 python3-jsonschema         # the API contract test checks answers against docs/openapi.json
)
as_root=()
[[ $(id -u) -eq 0 ]] || as_root=(sudo)
export DEBIAN_FRONTEND=noninteractive
"${as_root[@]}" apt-get update
"${as_root[@]}" apt-get install -y --no-install-recommends "${packages[@]}"
