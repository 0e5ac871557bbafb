#!/usr/bin/env bash
# Makes the DDS Security credentials of one fleet (docs/security.md, "DDS Security"): an identity
# CA and a permissions CA, and for every participant of the fleet (each robot of the fleet file,
# request_server, sim_world, and any --extra NAME) a private key, an identity certificate
# (CN=NAME) and its permissions document signed by the permissions CA; and the governance
# document, signed too: no unauthenticated participant joins the domain, discovery, liveliness
# and every topic's data are encrypted, and reading and writing are access-controlled.
#
# Who may write what (the permissions): only request_server writes requests, notices and
# cancellations; only robots write auction calls, bids, offers, awards, replies, task events,
# legs, states and presence; only sim_world writes the clock and the bodies; a robot writes
# motion commands only in its own partition (robot/NAME), which is all sim_world reads them in.
# Every participant may read every topic. An --extra NAME (a test's or a benchmark's monitor)
# may only read.
#
# Usage: make-fleet-credentials.sh --fleet FILE --out DIR [--extra NAME]... [--domain-max N]
# Writes DIR/identity_ca.pem, DIR/permissions_ca.pem, DIR/governance.p7s and, per participant,
# DIR/NAME/{key.pem,cert.pem,permissions.p7s}. Keys are 0600. The CAs' keys go to DIR/ca/: keep
# them off the robots. Run again on the same DIR, it keeps the CAs and every identity there and
# makes those missing (a robot added, a folder removed to rotate its key).
set -euo pipefail
fleet='' out='' extras=() domain_max=230
usage() { sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'; }
while [[ $# -gt 0 ]]; do
  case $1 in
    --fleet) fleet=${2:?--fleet needs FILE}; shift 2 ;;
    --out) out=${2:?--out needs DIR}; shift 2 ;;
    --extra) extras+=("${2:?--extra needs NAME}"); shift 2 ;;
    --domain-max) domain_max=${2:?--domain-max needs N}; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "make-fleet-credentials.sh: unknown argument '$1'" >&2; usage >&2; exit 2 ;;
  esac
done
[[ -n $fleet && -n $out ]] || { echo "make-fleet-credentials.sh: give --fleet FILE and --out DIR" >&2; exit 2; }
[[ -f $fleet ]] || { echo "make-fleet-credentials.sh: no fleet file $fleet" >&2; exit 2; }
command -v openssl > /dev/null || { echo "make-fleet-credentials.sh: no openssl" >&2; exit 1; }

# Robots per class, in the fleet file's order (one "robots": count per class): R<class>_<index>.
mapfile -t counts < <(sed -n 's/.*"robots": *\([0-9][0-9]*\).*/\1/p' "$fleet")
[[ ${#counts[@]} -gt 0 ]] || { echo "make-fleet-credentials.sh: no classes in $fleet" >&2; exit 2; }
robots=()
for cls in "${!counts[@]}"; do
  for ((i = 0; i < counts[cls]; ++i)); do robots+=("R${cls}_${i}"); done
done

umask 077
mkdir -p "$out/ca"
log=$out/ca/openssl.log
: > "$log"
ssl() { openssl "$@" >> "$log" 2>&1 || { tail -n 5 "$log" >&2; exit 1; }; }
new_ca() {  # NAME FILE_STEM
  ssl req -x509 -new -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -sha256 -days 3650 \
    -subj "/O=hmr-fleet/CN=$1" -keyout "$out/ca/$2.key" -out "$out/$2.pem"
}
[[ -e $out/identity_ca.pem ]] || new_ca "hmr-fleet identity CA" identity_ca
[[ -e $out/permissions_ca.pem ]] || new_ca "hmr-fleet permissions CA" permissions_ca
sign() { ssl smime -sign -in "$1" -text -out "$2" -signer "$out/permissions_ca.pem" -inkey "$out/ca/permissions_ca.key"; }

cat > "$out/ca/governance.xml" <<XML
<?xml version="1.0" encoding="utf-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>$domain_max</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
XML
sign "$out/ca/governance.xml" "$out/governance.p7s"

topics_xml() { local t; for t in "$@"; do printf '<topic>%s</topic>' "$t"; done; }
# permissions NAME "WRITE-TOPICS" [PARTITION-OF-MOTION-COMMANDS]
permissions() {
  local name=$1 writes=$2 own_partition=${3:-} publish=''
  # shellcheck disable=SC2086
  [[ -n $writes ]] && publish="<publish><topics>$(topics_xml $writes)</topics><partitions><partition>*</partition></partitions></publish>"
  [[ -n $own_partition ]] && publish+="<publish><topics><topic>hmr/motion_commands</topic></topics><partitions><partition>$own_partition</partition></partitions></publish>"
  cat > "$out/$name/permissions.xml" <<XML
<?xml version="1.0" encoding="utf-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$name">
      <subject_name>CN=$name,O=hmr-fleet</subject_name>
      <validity><not_before>2020-01-01T00:00:00</not_before><not_after>2099-12-31T23:59:59</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>$domain_max</max></id_range></domains>
        $publish
        <subscribe><topics><topic>*</topic></topics><partitions><partition>*</partition></partitions></subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
XML
  sign "$out/$name/permissions.xml" "$out/$name/permissions.p7s"
}
identity() {  # NAME; one that has its certificate already keeps it (rotation: docs/security.md)
  [[ -s $out/$1/cert.pem && -s $out/$1/key.pem ]] && return 0
  mkdir -p "$out/$1"
  ssl req -new -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -sha256 -subj "/O=hmr-fleet/CN=$1" \
    -keyout "$out/$1/key.pem" -out "$out/$1/request.csr"
  ssl x509 -req -in "$out/$1/request.csr" -CA "$out/identity_ca.pem" -CAkey "$out/ca/identity_ca.key" \
    -CAcreateserial -CAserial "$out/ca/identity_ca.srl" -sha256 -days 3650 -out "$out/$1/cert.pem"
  rm -f "$out/$1/request.csr"
}

robot_topics="hmr/auction_calls hmr/bids hmr/offers hmr/awards hmr/award_replies hmr/task_events hmr/legs hmr/robot_states hmr/robot_presence"
identity request_server && permissions request_server "hmr/requests hmr/request_notices hmr/cancels"
identity sim_world && permissions sim_world "hmr/clock hmr/world_robots"
for r in "${robots[@]}"; do
  identity "$r" && permissions "$r" "$robot_topics" "robot/$r"
done
for e in "${extras[@]}"; do identity "$e" && permissions "$e" ""; done
chmod 0644 "$out"/*.pem "$out"/governance.p7s "$out"/*/cert.pem "$out"/*/permissions.p7s
echo "made DDS Security credentials for ${#robots[@]} robots, request_server, sim_world${extras:+ and ${extras[*]}} in $out"
