#!/usr/bin/env bash
# Makes the DDS Security files of a Vantage deployment (docs/security.md): a certificate authority
# (ECDSA P-256), one identity per process that joins the domain (key, certificate signed by the
# CA), the domain governance and each identity's permissions, generated from the permission table
# in common/dds/src/security.cpp (vantage_security_policy) and signed by the CA (S/MIME).
#
#   deploy/security/make_identities.sh DIR [--days N] [--bin BUILD/bin] [--identity NAME ...] [--test]
#
# --test adds the benchmark identities (test_ping, test_echo) and their topics: for a test CA only.
# DIR/ca/        ca.pem, ca.key: the CA. Keep ca.key on this machine only (it signs everything).
# DIR/<name>/    ca.pem, cert.pem, key.pem, governance.p7s, permissions.p7s: what one process needs,
#                given to it as --security-dir DIR/<name>. Copy each host's folders to that host.
# An existing DIR/ca is reused (identities are added or renewed under the same CA). Keys are
# written mode 0600, folders 0700.
set -euo pipefail

die() { echo "make_identities.sh: $*" >&2; exit 2; }

[[ $# -ge 1 && $1 != -* ]] || die "usage: make_identities.sh DIR [--days N] [--bin BUILD/bin] [--identity NAME ...]"
dir=$1
shift
days=365
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
bin=${VANTAGE_BUILD_DIR:-$here/../../build}/bin
identities=()
test=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --days) [[ ${2:-} =~ ^[1-9][0-9]*$ ]] || die "--days: a whole number of days, not '${2:-}'"; days=$2; shift 2 ;;
    --bin) [[ -n ${2:-} ]] || die "--bin: give the build's bin folder"; bin=$2; shift 2 ;;
    --test) test=(--test); shift ;;
    --identity) [[ -n ${2:-} ]] || die "--identity: give a name (vantage_security_policy --list)"; identities+=("$2"); shift 2 ;;
    *) die "unknown argument '$1'" ;;
  esac
done
command -v openssl >/dev/null || die "openssl is not installed (Debian package openssl)"
policy=$bin/vantage_security_policy
[[ -x $policy ]] || die "$policy is not built (cmake --build <build> --target vantage_security_policy, or --bin)"
if [[ ${#identities[@]} -eq 0 ]]; then
  mapfile -t identities < <("$policy" --list "${test[@]}")
fi

umask 077
mkdir -p "$dir/ca"
log=$dir/ca/openssl.log
: >"$log"
ossl() { openssl "$@" >>"$log" 2>&1 || die "openssl $1 failed (log: $log): $(tail -n 3 "$log")"; }

ca_key=$dir/ca/ca.key
ca=$dir/ca/ca.pem
if [[ ! -f $ca_key || ! -f $ca ]]; then
  # The CA signs the documents itself (S/MIME): digitalSignature besides keyCertSign, or OpenSSL
  # refuses the signer ("unsuitable certificate purpose").
  ossl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -sha256 -nodes -days "$((days + 1))" \
    -subj "/CN=vantage.ca" -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature" \
    -keyout "$ca_key" -out "$ca"
fi

# Permissions are valid from an hour ago (hosts' clocks a little apart) for the certificates' days.
not_before=$(date -u -d '-1 hour' +%Y-%m-%dT%H:%M:%S)
not_after=$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)
unsigned=$dir/ca/unsigned
rm -rf "$unsigned"
args=()
for id in "${identities[@]}"; do args+=(--identity "$id"); done
"$policy" --out "$unsigned" --not-before "$not_before" --not-after "$not_after" "${args[@]}" "${test[@]}" ||
  die "vantage_security_policy failed"
# Fast DDS verifies each document as OpenSSL does (PKCS7_verify): check it here, with a clear message.
sign() {
  ossl smime -sign -text -in "$1" -out "$2" -signer "$ca" -inkey "$ca_key"
  ossl smime -verify -text -in "$2" -CAfile "$ca" -out /dev/null
}
sign "$unsigned/governance.xml" "$dir/ca/governance.p7s"

ext=$dir/ca/identity.ext
printf 'basicConstraints=critical,CA:FALSE\nkeyUsage=critical,digitalSignature,keyAgreement\n' >"$ext"
for id in "${identities[@]}"; do
  out=$dir/$id
  mkdir -p "$out"
  ossl req -new -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -sha256 -nodes -subj "/CN=vantage.$id" \
    -keyout "$out/key.pem" -out "$out/cert.csr"
  ossl x509 -req -in "$out/cert.csr" -CA "$ca" -CAkey "$ca_key" -CAcreateserial -CAserial "$dir/ca/ca.srl" -sha256 \
    -days "$days" -extfile "$ext" -out "$out/cert.pem"
  rm -f "$out/cert.csr"
  sign "$unsigned/$id/permissions.xml" "$out/permissions.p7s"
  cp "$ca" "$out/ca.pem"
  cp "$dir/ca/governance.p7s" "$out/governance.p7s"
  chmod 0600 "$out/key.pem"
done
echo "make_identities.sh: CA $ca; ${#identities[@]} identities in $dir (${identities[*]}), valid $days days"
