#!/usr/bin/env bash
# make-pki.sh: the DDS Security material for a framegraph deployment, made with Debian's openssl.
#
#   deploy/security/make-pki.sh OUT [options]
#
# Makes, in OUT (docs/security.md explains every file and how to rotate them):
#   ca/identity_ca.pem, ca/identity_ca_key.pem         identity CA (signs the participants' certificates)
#   ca/permissions_ca.pem, ca/permissions_ca_key.pem   permissions CA (signs governance and permissions)
#   governance.xml, governance.p7s                     the domain rules, S/MIME-signed by the permissions CA
#   <role>/ for each role server, client, publisher, admin (and --identity NAME:ROLE):
#     identity.pem, identity_key.pem    its identity certificate (subject CN=<name>,O=<org>) and key
#     permissions.xml, permissions.p7s  what it may publish and subscribe, signed for its subject
#     identity_ca.pem, permissions_ca.pem, governance.p7s   copies, so <role>/ alone can be mounted
#     cyclonedds.xml                    a complete Cyclone DDS configuration: CYCLONEDDS_URI=file://OUT/<role>/cyclonedds.xml
#
# The CA keys stay in OUT/ca/ and belong on no participant's machine.
#
# Options:
#   --domains LIST       domain ids the governance and permissions cover: "all" (default) or a
#                        comma list of ids and ranges, e.g. "0,7,10-20"
#   --interface IF       a real network: Cyclone on interface IF with multicast discovery (default:
#                        loopback only: lo, no multicast, unicast peer 127.0.0.1)
#   --peer ADDR          a unicast discovery peer (repeatable); with --interface, turns multicast off
#   --max-participants N MaxAutoParticipantIndex of the XMLs (default 160, as the embedded config)
#   --days N             validity of new identity certificates and of the permissions, which follow
#                        them (default 365)
#   --ca-days N          validity of new CA certificates (default 3650: identities are renewed
#                        under the same CAs)
#   --org NAME           O= of every subject (default framegraph)
#   --protection KIND    ENCRYPT (default), SIGN or NONE: how discovery, liveliness, every RTPS
#                        message and the topics' data are protected (NONE still authenticates and
#                        enforces the permissions; it only sends in clear text)
#   --identity NAME:ROLE also issue identity NAME (CN=NAME) with ROLE's permissions, in OUT/NAME/
#                        (repeatable), e.g. a second server or one identity per robot
#   --expired NAME:ROLE  the same, but its certificate's validity ended yesterday (for tests)
#   --expires-in NAME:ROLE:SECONDS  the same, but its certificate expires SECONDS from now (for
#                        tests of what happens at expiry)
#   --owner UID[:GID]    give each identity's directory and files to UID (e.g. 10001, the user of
#                        framegraph's image, so a container that mounts OUT/<role>/ can read its
#                        key; needs root); the CA keys stay with the user running the script
#   --plugin-dir DIR     where libdds_security_{auth,ac,crypto}.so are (default: Debian's
#                        libddsc0debian folder, found with dpkg -L)
#   --force              replace existing keys and certificates (new CAs: every participant then
#                        needs the new files)
#
# Idempotent: keys and certificates that exist are kept (and checked against their CA), documents
# are re-signed only when their content changes, the XMLs are rewritten when theirs does. Without --force it never
# overwrites a key. Prints what it made or kept.
#
# The file paths in each cyclonedds.xml are ${FRAMEGRAPH_PKI_DIR:-OUT/<role>}/...: unset, they name
# the files where this script put them; a container that mounts OUT/<role>/ (a volume, a Kubernetes
# Secret) at another path sets FRAMEGRAPH_PKI_DIR to it (deploy/compose.security.yaml, deploy/k8s/).
set -euo pipefail

readonly kRoles=(server client publisher admin)

usage() {
  sed -n '2,/^set -euo/p' "$0" | sed -e '$d' -e 's/^# \{0,1\}//'
}
die() {
  echo "make-pki.sh: $*" >&2
  exit 2
}

out=""
domains=all
interface=""
peers=()
max_participants=160
days=365
ca_days=3650
org=framegraph
protection=ENCRYPT
plugin_dir=""
owner=""
force=0
extra=()       # NAME:ROLE
expired=()     # NAME:ROLE
expires_in=()  # NAME:ROLE:SECONDS
while (($#)); do
  case "$1" in
    --domains) domains=${2:?--domains needs a list}; shift 2 ;;
    --interface) interface=${2:?--interface needs a name}; shift 2 ;;
    --peer) peers+=("${2:?--peer needs an address}"); shift 2 ;;
    --max-participants) max_participants=${2:?}; shift 2 ;;
    --days) days=${2:?--days needs a number}; shift 2 ;;
    --ca-days) ca_days=${2:?--ca-days needs a number}; shift 2 ;;
    --org) org=${2:?--org needs a name}; shift 2 ;;
    --protection) protection=${2:?--protection needs ENCRYPT, SIGN or NONE}; shift 2 ;;
    --identity) extra+=("${2:?--identity needs NAME:ROLE}"); shift 2 ;;
    --expired) expired+=("${2:?--expired needs NAME:ROLE}"); shift 2 ;;
    --expires-in) expires_in+=("${2:?--expires-in needs NAME:ROLE:SECONDS}"); shift 2 ;;
    --plugin-dir) plugin_dir=${2:?}; shift 2 ;;
    --owner) owner=${2:?--owner needs UID[:GID]}; shift 2 ;;
    --force) force=1; shift ;;
    -h | --help) usage; exit 0 ;;
    -*) die "unknown option '$1' (--help lists them)" ;;
    *)
      [[ -z $out ]] || die "one output directory only (got '$out' and '$1')"
      out=$1
      shift
      ;;
  esac
done
[[ -n $out ]] || { usage >&2; exit 2; }
command -v openssl >/dev/null || die "openssl is not installed (apt-get install openssl; scripts/setup.sh does)"

[[ $days =~ ^[1-9][0-9]{0,4}$ ]] || die "--days must be a whole number of days, 1-99999 (got '$days')"
[[ $ca_days =~ ^[1-9][0-9]{0,4}$ ]] || die "--ca-days must be a whole number of days, 1-99999 (got '$ca_days')"
[[ $max_participants =~ ^[1-9][0-9]{0,3}$ ]] || die "--max-participants must be 1-9999 (got '$max_participants')"
[[ $org =~ ^[A-Za-z0-9][A-Za-z0-9\ ._-]*$ ]] || die "--org: letters, digits, space, . _ - only (got '$org')"
case "$protection" in ENCRYPT | SIGN | NONE) ;; *) die "--protection must be ENCRYPT, SIGN or NONE (got '$protection')" ;; esac
if [[ -n $interface ]]; then
  [[ $interface =~ ^[A-Za-z0-9_.:@-]{1,15}$ || $interface =~ ^\$\{[A-Z_][A-Z0-9_]*\}$ ]] ||
    die "--interface: an interface name such as eth0 or \${VAR} (got '$interface')"
fi
[[ -z $owner || $owner =~ ^[0-9]+(:[0-9]+)?$ ]] || die "--owner wants a numeric UID[:GID] (got '$owner')"
for p in "${peers[@]}"; do
  [[ $p =~ ^[A-Za-z0-9_.:-]+$ ]] || die "--peer: a host name or address (got '$p')"
done

# The domain ids as governance/permissions XML (<id> and <id_range> elements).
domains_xml() {
  if [[ $domains == all ]]; then
    printf '<id_range><min>0</min><max>230</max></id_range>'
    return
  fi
  local part lo hi
  local -a parts
  IFS=, read -ra parts <<<"$domains"
  ((${#parts[@]} > 0)) || die "--domains: empty list"
  for part in "${parts[@]}"; do
    if [[ $part =~ ^([0-9]{1,3})$ ]]; then
      ((part <= 230)) || die "--domains: $part is not a DDS domain id (0-230, the most Cyclone accepts in security documents)"
      printf '<id>%d</id>' "$((10#$part))"
    elif [[ $part =~ ^([0-9]{1,3})-([0-9]{1,3})$ ]]; then
      lo=$((10#${BASH_REMATCH[1]})) hi=$((10#${BASH_REMATCH[2]}))
      ((lo <= hi && hi <= 230)) || die "--domains: bad range '$part' (want LOW-HIGH within 0-230)"
      printf '<id_range><min>%d</min><max>%d</max></id_range>' "$lo" "$hi"
    else
      die "--domains: '$part' is neither an id nor a range LOW-HIGH"
    fi
  done
}
domains_xml >/dev/null  # validate before touching anything
domain_ids_xml=$(domains_xml)
readonly domain_ids_xml

# Identities to issue: NAME ROLE VALIDITY ("" = --days, "expired", or "in:SECONDS").
declare -a id_names=() id_roles=() id_validity=()
add_identity() {
  local name=$1 role=$2 validity=$3 r known=0 n
  [[ $name =~ ^[a-z][a-z0-9_-]{0,62}$ ]] || die "identity name '$name': lower-case letters, digits, _ and - only"
  [[ $name != ca ]] || die "identity name 'ca' is taken by the CA directory"
  for r in "${kRoles[@]}"; do [[ $role == "$r" ]] && known=1; done
  ((known)) || die "identity $name: unknown role '$role' (server, client, publisher, admin)"
  for n in "${id_names[@]}"; do [[ $n != "$name" ]] || die "identity $name given twice"; done
  id_names+=("$name") id_roles+=("$role") id_validity+=("$validity")
}
for r in "${kRoles[@]}"; do add_identity "$r" "$r" ""; done
for spec in "${extra[@]}"; do
  [[ $spec == *:* ]] || die "--identity wants NAME:ROLE (got '$spec')"
  add_identity "${spec%%:*}" "${spec#*:}" ""
done
for spec in "${expired[@]}"; do
  [[ $spec == *:* ]] || die "--expired wants NAME:ROLE (got '$spec')"
  add_identity "${spec%%:*}" "${spec#*:}" expired
done
for spec in "${expires_in[@]}"; do
  [[ $spec =~ ^([^:]+):([^:]+):([1-9][0-9]{0,7})$ ]] || die "--expires-in wants NAME:ROLE:SECONDS (got '$spec')"
  add_identity "${BASH_REMATCH[1]}" "${BASH_REMATCH[2]}" "in:${BASH_REMATCH[3]}"
done

# Debian's security plugins: in libddsc0debian's private folder, which is not on libddsc's
# runpath, so the XML names them by full path.
if [[ -z $plugin_dir ]]; then
  auth_so=$(dpkg -L libddsc0debian 2>/dev/null | grep '/libdds_security_auth\.so$' | head -1 || true)
  [[ -n $auth_so ]] || die "cannot find libdds_security_auth.so with dpkg -L libddsc0debian; name the folder with --plugin-dir"
  plugin_dir=$(dirname "$auth_so")
fi
for lib in auth ac crypto; do
  [[ -f $plugin_dir/libdds_security_$lib.so ]] || die "$plugin_dir/libdds_security_$lib.so is missing (--plugin-dir)"
done

mkdir -p "$out"
out=$(cd "$out" && pwd)
umask 077  # keys: owner only (the certificates and documents are made readable below)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

made() { printf '  made   %s\n' "${1#"$out"/}"; }
kept() { printf '  kept   %s\n' "${1#"$out"/}"; }

# new_key FILE: an EC P-256 key (Cyclone 0.10's auth plugin takes RSA-2048 or EC prime256v1; EC
# makes the handshake cheaper). Returns 1 if FILE exists and is kept.
new_key() {
  if [[ -f $1 && $force == 0 ]]; then
    kept "$1"
    return 1
  fi
  openssl ecparam -name prime256v1 -genkey -noout -out "$1.new" 2>"$tmp/err" || { cat "$tmp/err" >&2; exit 1; }
  mv -f "$1.new" "$1"
  chmod 600 "$1"
  made "$1"
}

# new_ca NAME FILE KEY: a self-signed CA certificate, valid for --ca-days.
new_ca() {
  local cn=$1 cert=$2 key=$3
  if [[ -f $cert && $force == 0 ]]; then
    kept "$cert"
    return
  fi
  openssl req -x509 -new -sha256 -key "$key" -days "$ca_days" -subj "/O=$org/CN=$cn" \
    -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature" \
    -out "$cert" 2>"$tmp/err" || { cat "$tmp/err" >&2; exit 1; }
  chmod 644 "$cert"
  made "$cert"
}

echo "make-pki.sh: $out (domains $domains, protection $protection, ${interface:-loopback})"
mkdir -p "$out/ca"
chmod 700 "$out/ca"
ca_dir=$out/ca
if ((!force)) && [[ ! -f $ca_dir/identity_ca_key.pem ]] && compgen -G "$out/*/identity.pem" >/dev/null; then
  die "$out has identity certificates but no identity CA key: not made by this script? (--force replaces all)"
fi
new_key "$ca_dir/identity_ca_key.pem" && rm -f "$ca_dir/identity_ca.pem"
new_ca "framegraph identity CA" "$ca_dir/identity_ca.pem" "$ca_dir/identity_ca_key.pem"
new_key "$ca_dir/permissions_ca_key.pem" && rm -f "$ca_dir/permissions_ca.pem"
new_ca "framegraph permissions CA" "$ca_dir/permissions_ca.pem" "$ca_dir/permissions_ca_key.pem"

# sign_document SRC P7S: S/MIME-signs SRC with the permissions CA, unless P7S already signs
# exactly SRC's content with the current permissions CA (re-signing changes the bytes every run).
sign_document() {
  local src=$1 p7s=$2
  if [[ -f $p7s && $force == 0 ]] &&
    openssl smime -verify -text -in "$p7s" -CAfile "$ca_dir/permissions_ca.pem" -out "$tmp/signed" 2>/dev/null &&
    cmp -s <(tr -d '\r' <"$tmp/signed") "$src"; then
    kept "$p7s"
    return
  fi
  openssl smime -sign -text -in "$src" -out "$p7s.new" -signer "$ca_dir/permissions_ca.pem" \
    -inkey "$ca_dir/permissions_ca_key.pem" 2>"$tmp/err" || { cat "$tmp/err" >&2; exit 1; }
  mv -f "$p7s.new" "$p7s"
  chmod 644 "$p7s"
  made "$p7s"
}

# write_if_changed FILE: stdin to FILE, reporting made/kept.
write_if_changed() {
  cat >"$tmp/new"
  if [[ -f $1 ]] && cmp -s "$tmp/new" "$1"; then
    kept "$1"
  else
    mv -f "$tmp/new" "$1"
    chmod 644 "$1"
    made "$1"
  fi
}

# ---- governance ---------------------------------------------------------------------------------
# One rule set for the domains: only authenticated participants, join access control, protected
# discovery, liveliness and RTPS messages; every topic access-controlled and protected. The catch-all
# rule last keeps other topics (ROS 2's, ddsperf's) usable by identities permitted to them (admin)
# and protected the same way; the first matching rule wins.
topic_rule() {
  local meta_data
  case "$protection" in
    ENCRYPT) meta_data=ENCRYPT ;;
    SIGN) meta_data=SIGN ;;
    NONE) meta_data=NONE ;;
  esac
  cat <<EOF
        <topic_rule>
          <topic_expression>$1</topic_expression>
          <enable_discovery_protection>$([[ $protection == NONE ]] && echo false || echo true)</enable_discovery_protection>
          <enable_liveliness_protection>$([[ $protection == NONE ]] && echo false || echo true)</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>$meta_data</metadata_protection_kind>
          <data_protection_kind>$meta_data</data_protection_kind>
        </topic_rule>
EOF
}
governance_xml() {
  cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- framegraph DDS Security governance (deploy/security/make-pki.sh; docs/security.md). -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>$domain_ids_xml</domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>$protection</discovery_protection_kind>
      <liveliness_protection_kind>$protection</liveliness_protection_kind>
      <rtps_protection_kind>$protection</rtps_protection_kind>
      <topic_access_rules>
$(topic_rule 'framegraph/*')
$(topic_rule 'rt/tf')
$(topic_rule 'rt/tf_static')
$(topic_rule '*')
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
}
governance_xml | write_if_changed "$out/governance.xml"
sign_document "$out/governance.xml" "$out/governance.p7s"

# ---- permissions --------------------------------------------------------------------------------
# The topics of each role (transport/include/framegraph/transport/topics.h, docs/security.md).
# Replies are written in one of 256 partitions framegraph.reply.<bucket>, requests in the replica's
# partition framegraph.server.<GUID prefix>; every other topic is in the default partition, which a
# rule without <partitions> covers.
readonly transform_topics="framegraph/tf framegraph/tf_static rt/tf rt/tf_static"

# ps_rule publish|subscribe "TOPICS" [PARTITION]
ps_rule() {
  local kind=$1 partition=${3:-} t
  local -a topics
  read -ra topics <<<"$2"  # no pathname expansion of "*"
  printf '        <%s>\n          <topics>\n' "$kind"
  for t in "${topics[@]}"; do printf '            <topic>%s</topic>\n' "$t"; done
  printf '          </topics>\n'
  [[ -z $partition ]] || printf '          <partitions><partition>%s</partition></partitions>\n' "$partition"
  printf '        </%s>\n' "$kind"
}

# The allow rules of a role. A participant's request/reply channel is the client's (a Client
# object always creates it: `framegraph publish` and `demo` use one too).
role_rules() {
  case "$1" in
    server)
      # Requests arrive in the replica's own partition, framegraph.server.<GUID prefix>; a replica
      # republishes the sets it accepts on framegraph/tf and framegraph/tf_static for the others,
      # and the pose streams it holds on framegraph/pose_streams (servers only).
      ps_rule subscribe "$transform_topics framegraph/pose_streams"
      ps_rule subscribe "framegraph/request" "framegraph.server.*"
      ps_rule publish "framegraph/pose framegraph/stats framegraph/tf framegraph/tf_static framegraph/pose_streams"
      ps_rule publish "framegraph/reply" "framegraph.reply.*"
      # A starting replica asks the serving ones for their frames before it serves, as a client
      # would, and finds the starting ones by their stats writers (server/catch_up.h).
      ps_rule publish "framegraph/request" "framegraph.server.*"
      ps_rule subscribe "framegraph/reply" "framegraph.reply.*"
      ps_rule subscribe "framegraph/stats"
      ;;
    client)
      ps_rule publish "framegraph/request" "framegraph.server.*"
      ps_rule subscribe "framegraph/pose framegraph/stats"
      ps_rule subscribe "framegraph/reply" "framegraph.reply.*"
      ;;
    publisher)
      ps_rule publish "$transform_topics"
      ps_rule publish "framegraph/request" "framegraph.server.*"
      ps_rule subscribe "framegraph/pose framegraph/stats"
      ps_rule subscribe "framegraph/reply" "framegraph.reply.*"
      ;;
    admin)
      ps_rule publish "*" "*"
      ps_rule subscribe "*" "*"
      ps_rule publish "*"
      ps_rule subscribe "*"
      ;;
  esac
}

# X.509 time (Dec 17 09:28:19 2026 GMT) -> XSD dateTime (2026-12-17T09:28:19).
xsd_time() { date -u -d "$1" +%Y-%m-%dT%H:%M:%S; }

permissions_xml() {  # NAME ROLE SUBJECT NOT_BEFORE NOT_AFTER
  cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- framegraph DDS Security permissions of identity $1, role $2 (deploy/security/make-pki.sh). -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$1">
      <subject_name>$3</subject_name>
      <validity>
        <not_before>$4</not_before>
        <not_after>$5</not_after>
      </validity>
      <allow_rule>
        <domains>$domain_ids_xml</domains>
$(role_rules "$2")
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
}

# The openssl ca database of this run (it is only used to set the validity dates: openssl x509 -req
# cannot put notAfter in the past, which --expired needs).
mkdir -p "$tmp/ca/newcerts"
: >"$tmp/ca/index.txt"
cat >"$tmp/ca/ca.cnf" <<EOF
[ ca ]
default_ca = framegraph
[ framegraph ]
database = $tmp/ca/index.txt
new_certs_dir = $tmp/ca/newcerts
serial = $tmp/ca/serial
default_md = sha256
policy = anything
unique_subject = no
copy_extensions = none
x509_extensions = participant
[ anything ]
organizationName = supplied
commonName = supplied
[ participant ]
basicConstraints = critical,CA:FALSE
keyUsage = critical,digitalSignature,keyAgreement
subjectKeyIdentifier = hash
authorityKeyIdentifier = keyid
EOF

# issue_cert NAME DIR VALIDITY: DIR/identity.pem for DIR/identity_key.pem, signed by the identity CA.
issue_cert() {
  local name=$1 dir=$2 validity_kind=$3 cert=$2/identity.pem
  local -a validity
  if [[ -f $cert && $force == 0 ]]; then
    openssl verify -CAfile "$ca_dir/identity_ca.pem" -no_check_time "$cert" >/dev/null 2>&1 ||
      die "$cert was not issued by $ca_dir/identity_ca.pem (--force replaces it)"
    openssl x509 -in "$cert" -noout -pubkey >"$tmp/cert.pub"
    openssl pkey -in "$dir/identity_key.pem" -pubout >"$tmp/key.pub"
    cmp -s "$tmp/cert.pub" "$tmp/key.pub" || die "$cert does not match $dir/identity_key.pem (--force replaces both)"
    kept "$cert"
    return
  fi
  case "$validity_kind" in
    expired) validity=(-startdate "$(date -u -d '-30 days' +%Y%m%d%H%M%SZ)" -enddate "$(date -u -d '-1 day' +%Y%m%d%H%M%SZ)") ;;
    in:*)  # from an hour ago (clock skew between hosts) until SECONDS from now
      validity=(-startdate "$(date -u -d '-1 hour' +%Y%m%d%H%M%SZ)"
        -enddate "$(date -u -d "+${validity_kind#in:} seconds" +%Y%m%d%H%M%SZ)") ;;
    *) validity=(-days "$days") ;;
  esac
  openssl req -new -key "$dir/identity_key.pem" -subj "/O=$org/CN=$name" -out "$tmp/$name.csr" 2>"$tmp/err" ||
    { cat "$tmp/err" >&2; exit 1; }
  rm -f "$tmp/ca/serial"
  openssl ca -batch -notext -create_serial -config "$tmp/ca/ca.cnf" -cert "$ca_dir/identity_ca.pem" \
    -keyfile "$ca_dir/identity_ca_key.pem" -in "$tmp/$name.csr" -out "$cert.new" "${validity[@]}" >"$tmp/err" 2>&1 ||
    { cat "$tmp/err" >&2; exit 1; }
  mv -f "$cert.new" "$cert"
  chmod 644 "$cert"
  made "$cert"
}

# The <Interfaces>/<AllowMulticast>/<Discovery> part of the XMLs.
network_xml() {
  local allow_multicast=false p
  if [[ -n $interface ]]; then
    ((${#peers[@]} > 0)) || allow_multicast=true
    printf '    <General>\n      <Interfaces><NetworkInterface name="%s"/></Interfaces>\n' "$interface"
  else
    printf '    <General>\n      <Interfaces><NetworkInterface name="lo"/></Interfaces>\n'
    ((${#peers[@]} > 0)) || peers=(127.0.0.1)
  fi
  printf '      <AllowMulticast>%s</AllowMulticast>\n    </General>\n' "$allow_multicast"
  printf '    <Discovery>\n      <ParticipantIndex>auto</ParticipantIndex>\n'
  printf '      <MaxAutoParticipantIndex>%s</MaxAutoParticipantIndex>\n' "$max_participants"
  if ((${#peers[@]} > 0)); then
    printf '      <Peers>\n'
    for p in "${peers[@]}"; do printf '        <Peer address="%s"/>\n' "$p"; done
    printf '      </Peers>\n'
  fi
  printf '    </Discovery>\n'
}

cyclone_xml() {  # NAME ROLE DIR
  local d="\${FRAMEGRAPH_PKI_DIR:-$3}"
  cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS configuration of framegraph identity $1 (role $2), DDS Security on
     (deploy/security/make-pki.sh; docs/security.md). Use as it is:
       CYCLONEDDS_URI=file://$3/cyclonedds.xml   (or --cyclone-config FILE)
     Its files are read from \$FRAMEGRAPH_PKI_DIR if set (this directory mounted elsewhere), else from
     $3. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
$(network_xml)
    <Security>
      <Authentication>
        <Library path="$plugin_dir/libdds_security_auth.so" initFunction="init_authentication" finalizeFunction="finalize_authentication"/>
        <IdentityCA>file:$d/identity_ca.pem</IdentityCA>
        <IdentityCertificate>file:$d/identity.pem</IdentityCertificate>
        <PrivateKey>file:$d/identity_key.pem</PrivateKey>
      </Authentication>
      <AccessControl>
        <Library path="$plugin_dir/libdds_security_ac.so" initFunction="init_access_control" finalizeFunction="finalize_access_control"/>
        <PermissionsCA>file:$d/permissions_ca.pem</PermissionsCA>
        <Governance>file:$d/governance.p7s</Governance>
        <Permissions>file:$d/permissions.p7s</Permissions>
      </AccessControl>
      <Cryptographic>
        <Library path="$plugin_dir/libdds_security_crypto.so" initFunction="init_crypto" finalizeFunction="finalize_crypto"/>
      </Cryptographic>
    </Security>
  </Domain>
</CycloneDDS>
EOF
}

# copy_public SRC DST: the CA certificates and the governance, beside each identity.
copy_public() {
  if [[ -f $2 ]] && cmp -s "$1" "$2"; then
    kept "$2"
  else
    cp -f "$1" "$2"
    chmod 644 "$2"
    made "$2"
  fi
}

for i in "${!id_names[@]}"; do
  name=${id_names[$i]} role=${id_roles[$i]} validity_kind=${id_validity[$i]}
  dir=$out/$name
  mkdir -p "$dir"
  chmod 755 "$dir"
  new_key "$dir/identity_key.pem" && rm -f "$dir/identity.pem"
  issue_cert "$name" "$dir" "$validity_kind"
  subject=$(openssl x509 -in "$dir/identity.pem" -noout -subject -nameopt RFC2253)
  subject=${subject#subject=}
  not_before=$(xsd_time "$(openssl x509 -in "$dir/identity.pem" -noout -startdate | cut -d= -f2)")
  not_after=$(xsd_time "$(openssl x509 -in "$dir/identity.pem" -noout -enddate | cut -d= -f2)")
  permissions_xml "$name" "$role" "$subject" "$not_before" "$not_after" | write_if_changed "$dir/permissions.xml"
  sign_document "$dir/permissions.xml" "$dir/permissions.p7s"
  copy_public "$ca_dir/identity_ca.pem" "$dir/identity_ca.pem"
  copy_public "$ca_dir/permissions_ca.pem" "$dir/permissions_ca.pem"
  copy_public "$out/governance.p7s" "$dir/governance.p7s"
  cyclone_xml "$name" "$role" "$dir" | write_if_changed "$dir/cyclonedds.xml"
  if [[ -n $owner ]]; then
    chown -R "$owner" "$dir" || die "cannot give $dir to $owner (--owner needs root)"
  fi
  printf '  %-10s role %-9s subject %s, valid %s .. %s%s\n' "$name" "$role" "$subject" "$not_before" "$not_after" \
    "$(case "$validity_kind" in expired) echo ' (EXPIRED, for tests)' ;; in:*) echo " (expires in ${validity_kind#in:} s, for tests)" ;; esac)"
done
echo "make-pki.sh: done. Use e.g. CYCLONEDDS_URI=file://$out/server/cyclonedds.xml framegraphd"
