#!/usr/bin/env bash
# Builds the base image hmr-fleet/bookworm-base from Debian's packages, for a Docker engine that
# reaches no image registry (FROM debian:bookworm cannot be pulled): a minimal Debian bookworm
# root made by `debootstrap --variant=minbase` from this machine's apt mirror, `docker import`ed.
# Usage: deploy/docker/make-base-image.sh [--force] [--mirror URL]   (as root; skips if the image exists)
#   --mirror URL: the Debian mirror to debootstrap from; default: the one this machine's apt uses
set -euo pipefail
image=hmr-fleet/bookworm-base
force=0
mirror=
while [[ $# -gt 0 ]]; do
  case $1 in
    --force) force=1 ;;
    --mirror) [[ $# -ge 2 && -n $2 ]] || { echo "make-base-image.sh: --mirror needs a URL" >&2; exit 2; }
              mirror=$2; shift ;;
    -h|--help) sed -n '2,6p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "make-base-image.sh: unknown argument '$1' (--force, --mirror URL, --help)" >&2; exit 2 ;;
  esac
  shift
done

if [[ $force -eq 0 ]] && docker image inspect "$image" >/dev/null 2>&1; then
  echo "make-base-image.sh: $image exists (--force rebuilds it)"
  exit 0
fi

# The Debian mirror this machine's apt uses for bookworm itself (not -updates or -security): from
# a deb822 .sources stanza whose Suites name bookworm, else a one-line "deb URI bookworm ..." entry.
# No default: a mirror host is the machine's to choose.
apt_mirror() {
  local f
  for f in /etc/apt/sources.list.d/*.sources; do
    [[ -f $f ]] && awk 'BEGIN {RS = ""} /(^|\n)Suites:([^\n]* )?bookworm( |\n|$)/ {
                         if (match($0, /(^|\n)URIs: *[^ \n]+/)) {u = substr($0, RSTART, RLENGTH); sub(/^\n?URIs: */, "", u); print u}}' "$f"
  done
  for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do
    [[ -f $f ]] && sed -E -n 's/^deb +(\[[^]]*\] +)?([^ ]+) +bookworm( .*)?$/\2/p' "$f"
  done
  return 0
}
from_host=0
if [[ -z $mirror ]]; then
  mirror=$(apt_mirror | head -1)
  [[ -n $mirror ]] || { echo "make-base-image.sh: no Debian bookworm mirror in this machine's apt sources" \
                             "(/etc/apt/sources.list, /etc/apt/sources.list.d/); give one with --mirror URL" >&2; exit 2; }
  from_host=1
fi

if ! command -v debootstrap >/dev/null; then
  echo "make-base-image.sh: installing debootstrap"
  install_debootstrap() { DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends debootstrap >/dev/null 2>&1; }
  install_debootstrap || { apt-get update >/dev/null 2>&1 && install_debootstrap; } \
    || { echo "make-base-image.sh: cannot install debootstrap (apt-get install debootstrap)" >&2; exit 1; }
fi

root=$(mktemp -d /tmp/hmr-bookworm-root.XXXXXX)
log=$(mktemp /tmp/hmr-debootstrap.XXXXXX.log)
trap 'rm -rf "$root"' EXIT
echo "make-base-image.sh: debootstrap --variant=minbase bookworm from $mirror (log $log)"
SECONDS=0
debootstrap --variant=minbase bookworm "$root" "$mirror" >"$log" 2>&1 \
  || { tail -n 20 "$log" >&2; echo "make-base-image.sh: debootstrap failed (log $log)" >&2; exit 1; }

# The image's apt sources: the host's when the mirror is the host's (security updates included),
# else the mirror given, so that apt-get in a Dockerfile reaches the same packages.
rm -f "$root/etc/apt/sources.list"
if [[ $from_host -eq 1 ]]; then
  for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list /etc/apt/sources.list.d/*.sources; do
    [[ -f $f ]] && cp "$f" "$root$f"
  done
else
  echo "deb $mirror bookworm main" >"$root/etc/apt/sources.list"
fi
# Smaller images: no apt caches, docs or man pages kept by later installs.
cat >"$root/etc/apt/apt.conf.d/90hmr-docker" <<'APT'
APT::Install-Recommends "false";
APT::Install-Suggests "false";
Dpkg::Options { "--force-confdef"; "--force-confold"; };
APT
cat >"$root/etc/dpkg/dpkg.cfg.d/90hmr-docker" <<'DPKG'
path-exclude /usr/share/doc/*
path-include /usr/share/doc/*/copyright
path-exclude /usr/share/man/*
path-exclude /usr/share/info/*
path-exclude /usr/share/locale/*
DPKG
rm -rf "$root"/var/cache/apt/archives/*.deb "$root"/var/lib/apt/lists/* "$root"/usr/share/doc/*/changelog* \
       "$root"/usr/share/man/* "$root"/usr/share/info/*
: >"$root/etc/resolv.conf"
: >"$root/etc/hostname"

echo "make-base-image.sh: importing as $image"
tar -C "$root" --numeric-owner -c . \
  | docker import --change 'CMD ["/bin/bash"]' --change 'ENV LANG=C.UTF-8' - "$image" >/dev/null
rm -f "$log"
echo "make-base-image.sh: $image built in ${SECONDS}s ($(docker image inspect -f '{{.Size}}' "$image" | awk '{printf "%.0f MB", $1/1e6}'))"
