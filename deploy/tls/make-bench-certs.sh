#!/usr/bin/env bash
# Makes a bench certificate authority and a server certificate it signs, for request_server's
# HTTPS (--tls-cert, --tls-key) on a test bench or a hospital without its own PKI
# (docs/security.md, "HTTPS"). Clients trust the CA: curl --cacert DIR/ca.crt, hmr_load --ca-cert.
# Usage: make-bench-certs.sh --out DIR [--dns NAME]... [--ip ADDRESS]... [--days N] [--force]
#   --out DIR     where ca.crt, ca.key, server.crt and server.key go (keys mode 0600)
#   --dns NAME    a host name clients use for the server (default: localhost and this host's name)
#   --ip ADDRESS  an address clients use for the server (default: 127.0.0.1)
#   --days N      validity of the server certificate (default 397, what browsers accept)
#   --force       replace a server certificate already in DIR (an existing CA is always reused,
#                 so devices that trust it keep trusting the new certificate)
set -euo pipefail
out='' days=397 force=0 dns=() ips=()
usage() { sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; }
while [[ $# -gt 0 ]]; do
  case $1 in
    --out) out=${2:?--out needs DIR}; shift 2 ;;
    --dns) dns+=("${2:?--dns needs NAME}"); shift 2 ;;
    --ip) ips+=("${2:?--ip needs ADDRESS}"); shift 2 ;;
    --days) days=${2:?--days needs N}; shift 2 ;;
    --force) force=1; shift ;;
    -h|--help) usage; exit 0 ;;
    *) echo "make-bench-certs.sh: unknown argument '$1'" >&2; usage >&2; exit 2 ;;
  esac
done
[[ -n $out ]] || { echo "make-bench-certs.sh: give --out DIR" >&2; exit 2; }
[[ $days =~ ^[1-9][0-9]*$ ]] || { echo "make-bench-certs.sh: --days takes a positive number, not '$days'" >&2; exit 2; }
command -v openssl > /dev/null || { echo "make-bench-certs.sh: no openssl (apt-get install openssl)" >&2; exit 1; }
[[ ${#dns[@]} -gt 0 ]] || dns=(localhost "$(hostname)")
[[ ${#ips[@]} -gt 0 ]] || ips=(127.0.0.1)
if [[ -e $out/server.crt && $force -eq 0 ]]; then
  echo "make-bench-certs.sh: $out/server.crt exists (--force replaces it)" >&2
  exit 1
fi
mkdir -p "$out"
umask 077  # keys are born owner-only
san=""
for d in "${dns[@]}"; do san+="${san:+,}DNS:$d"; done
for i in "${ips[@]}"; do san+="${san:+,}IP:$i"; done

if [[ ! -e $out/ca.crt || ! -e $out/ca.key ]]; then
  openssl req -x509 -new -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -sha256 -days 3650 \
    -subj "/O=hmr-fleet bench/CN=hmr-fleet bench CA" \
    -addext "basicConstraints=critical,CA:TRUE,pathlen:0" -addext "keyUsage=critical,keyCertSign,cRLSign" \
    -keyout "$out/ca.key" -out "$out/ca.crt" 2> "$out/.openssl.log"
  echo "made the bench CA $out/ca.crt (its key $out/ca.key: keep it off the server)"
fi
openssl req -new -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -sha256 \
  -subj "/O=hmr-fleet bench/CN=${dns[0]}" -keyout "$out/server.key" -out "$out/server.csr" 2>> "$out/.openssl.log"
openssl x509 -req -in "$out/server.csr" -CA "$out/ca.crt" -CAkey "$out/ca.key" -CAcreateserial -sha256 \
  -days "$days" -out "$out/server.crt" \
  -extfile <(printf 'subjectAltName=%s\nbasicConstraints=critical,CA:FALSE\nkeyUsage=critical,digitalSignature\nextendedKeyUsage=serverAuth\n' "$san") \
  2>> "$out/.openssl.log"
rm -f "$out/server.csr" "$out/ca.srl" "$out/.openssl.log"
chmod 0644 "$out/ca.crt" "$out/server.crt"
echo "made $out/server.crt for $san, valid $days days, and its key $out/server.key"
