#!/usr/bin/env bash
# Proves the Dockerfile's runtime stage without a Docker engine: debootstraps a
# minimal bookworm root, installs ONLY `scripts/install-deps.sh --runtime` (the list the
# Dockerfile's runtime stage installs), copies the server binary and robots/ in, starts the
# server inside the chroot as an unprivileged user and asks /healthz and one /render.
#   sudo tests/deploy/runtime-chroot.sh [build-dir]      (needs root, debootstrap, network to the Debian mirror)
set -euo pipefail
cd "$(dirname "$0")/../.."
BUILD=${1:-build}
SERVER=$BUILD/server/chaindyn-server
[[ -x $SERVER ]] || { echo "no $SERVER"; exit 1; }
[[ $(id -u) -eq 0 ]] || { echo "runtime-chroot: needs root (chroot)"; exit 1; }
command -v debootstrap >/dev/null || { echo "debootstrap not installed"; exit 1; }
MIRROR=$(awk '/^URIs:/{print $2; exit}' /etc/apt/sources.list.d/debian.sources 2>/dev/null || true)
MIRROR=${MIRROR:-http://deb.debian.org/debian}

CACHE=${CHAINDYN_CHROOT_CACHE:-/var/tmp/chaindyn-bookworm-minbase.tar}
ROOT=$(mktemp -d /var/tmp/chaindyn-root.XXXXXX)
cleanup() {
  [[ -n ${spid:-} ]] && kill "$spid" 2>/dev/null || true
  for m in proc dev/pts dev; do umount -l "$ROOT/$m" 2>/dev/null || true; done
  rm -rf "$ROOT"
}
trap cleanup EXIT

if [[ -f $CACHE ]]; then
  tar -C "$ROOT" -xf "$CACHE"
else
  # A mirror that cannot be reached is not a failure of the runtime list: skip, loudly.
  if ! debootstrap --variant=minbase bookworm "$ROOT" "$MIRROR" > /tmp/debootstrap.log 2>&1; then
    tail -30 /tmp/debootstrap.log
    if grep -qiE 'Failed getting release file|Couldn.t download|Temporary failure|Could not resolve' /tmp/debootstrap.log; then
      echo "SKIP runtime-chroot: the Debian mirror $MIRROR is not reachable"; exit 0
    fi
    exit 1
  fi
  tar -C "$ROOT" -cf "$CACHE" .
fi
chmod 0755 "$ROOT"   # mktemp made it 0700; the unprivileged server user must traverse it
mount -t proc proc "$ROOT/proc"
mount --bind /dev "$ROOT/dev"
cp /etc/resolv.conf "$ROOT/etc/resolv.conf" 2>/dev/null || true
[[ -f /etc/apt/sources.list.d/debian.sources ]] && cp /etc/apt/sources.list.d/debian.sources "$ROOT/etc/apt/sources.list.d/" && rm -f "$ROOT/etc/apt/sources.list"

install -D -m 0755 scripts/install-deps.sh "$ROOT/tmp/install-deps.sh"
chroot "$ROOT" apt-get update -qq > /tmp/runtime-install.log 2>&1 \
  || { tail -10 /tmp/runtime-install.log; echo "SKIP runtime-chroot: apt-get update failed in the chroot (mirror unreachable)"; exit 0; }
chroot "$ROOT" /tmp/install-deps.sh --runtime > /tmp/runtime-install.log 2>&1 || { tail -30 /tmp/runtime-install.log; exit 1; }
install -D -m 0755 "$SERVER" "$ROOT/usr/local/bin/chaindyn-server"
install -D -m 0755 "$BUILD/meshconv/chaindyn-meshconv" "$ROOT/usr/local/bin/chaindyn-meshconv"
install -D -m 0755 "$BUILD/render/chaindyn-renderer" "$ROOT/usr/local/bin/chaindyn-renderer"
mkdir -p "$ROOT/opt/chaindyn" && cp -r robots "$ROOT/opt/chaindyn/robots"
chroot "$ROOT" /bin/sh -c 'id chaindyn >/dev/null 2>&1 || useradd --uid 10001 --no-create-home chaindyn; mkdir -p /var/lib/chaindyn/data && chown -R chaindyn /var/lib/chaindyn'

missing=$(chroot "$ROOT" ldd /usr/local/bin/chaindyn-server /usr/local/bin/chaindyn-meshconv /usr/local/bin/chaindyn-renderer | grep 'not found' || true)
[[ -z $missing ]] || { echo "FAIL: libraries missing in the runtime root:"; echo "$missing"; exit 1; }

PORT=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
chroot --userspec=10001:10001 "$ROOT" /usr/local/bin/chaindyn-server --host 127.0.0.1 --port "$PORT" \
  --robots /opt/chaindyn/robots --package-path /opt/chaindyn/robots --data /var/lib/chaindyn/data \
  > /tmp/runtime-server.log 2>&1 &
spid=$!
for _ in $(seq 1 100); do curl -fsS -o /dev/null "http://127.0.0.1:$PORT/healthz" 2>/dev/null && break; sleep 0.1; done
curl -fsS "http://127.0.0.1:$PORT/healthz" || { cat /tmp/runtime-server.log; exit 1; }
echo
curl -fsS -X POST "http://127.0.0.1:$PORT/render" -H 'Content-Type: application/json' \
  -d '{"robot":"panda","q":[0,-0.5,0,-2,0,1.6,0.8,0.02,0.02],"width":320,"height":240}' -o /tmp/runtime-render.png \
  || { cat /tmp/runtime-server.log; exit 1; }
[[ $(head -c 8 /tmp/runtime-render.png | od -An -tx1 | tr -d ' \n') == 89504e470d0a1a0a ]] || { echo "FAIL: /render is not a PNG"; exit 1; }
echo "PASS runtime-chroot: /healthz and /render answered from a minimal bookworm with only the runtime packages"
