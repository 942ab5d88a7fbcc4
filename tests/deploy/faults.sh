#!/usr/bin/env bash
# Fault-injection proofs (docs/faults.md):
#   tests/deploy/faults.sh [build-dir] [faults.py options, e.g. --cases 1,3 --seed 42]
#  1. kill -9 during concurrent uploads and simulation writes, restart: every acknowledged
#     write intact (same bytes), nothing half-written listed, stale temps swept at start-up;
#  2. disk full (data dir on an 8 MB tmpfs; needs root, else a loud SKIP): 507 problem
#     documents, earlier entries intact, writes work again after freeing space;
#  3. clients that disconnect mid-response / stop reading: the others all get 200, no 5xx;
#  4. slow (slowloris) and oversized requests: header and body deadlines, the per-address worker
#     share (another address answered within 1 s with --threads 16), nginx in front.
# Own free ports, own temp dir, everything cleaned up on exit; exit code 1 if a case failed.
set -euo pipefail
cd "$(dirname "$0")/../.."
BUILD=${1:-build}
shift || true
SERVER=$BUILD/server/chaindyn-server
[[ -x $SERVER ]] || { echo "FAIL: no $SERVER"; exit 1; }
command -v python3 >/dev/null || { echo "FAIL: python3 not installed"; exit 1; }
NGINX=$(command -v nginx || { [[ -x /usr/sbin/nginx ]] && echo /usr/sbin/nginx; } || true)

WORK=$(mktemp -d /tmp/chaindyn-faults.XXXXXX)
FULL=$WORK/full
mounted=0
cleanup() {
  # faults.py stops its own servers and nginx; this is the backstop for the mount and files.
  if [[ $mounted -eq 1 ]]; then umount "$FULL" 2>/dev/null || umount -l "$FULL" 2>/dev/null || true; fi
  rm -rf "$WORK"
}
trap cleanup EXIT

# Case 2 needs a small file system of its own: a tmpfs (root only).
TMPFS=()
mkdir -p "$FULL"
if [[ $(id -u) -eq 0 ]] && mount -t tmpfs -o size=8m,mode=0755 chaindyn-faults "$FULL" 2>/dev/null; then
  mounted=1
  TMPFS=(--tmpfs "$FULL")
else
  echo "SKIP case 2 (disk full): cannot mount a tmpfs (not root or not allowed) ***********************"
fi

start=$(date +%s)
set +e
python3 tests/deploy/faults.py --server "$SERVER" --work "$WORK" "${TMPFS[@]}" ${NGINX:+--nginx "$NGINX"} "$@"
rc=$?
set -e
if [[ $rc -ne 0 ]]; then
  for f in "$WORK"/*.log; do [[ -e $f ]] && { echo "--- $f (last 15 lines)"; tail -15 "$f"; }; done
  echo "FAIL faults ($(( $(date +%s) - start )) s)"
  exit 1
fi
echo "PASS faults ($(( $(date +%s) - start )) s)"
