#!/usr/bin/env bash
# The container image, built and run as users do:
#  1. a Docker engine: installs docker.io if missing, starts dockerd (niced) if none answers;
#  2. the base: debian:bookworm-slim from the registry, or, when the registry cannot be
#     reached, a debootstrapped minimal bookworm imported under that name (the root is cached
#     in $CHAINDYN_CHROOT_CACHE, shared with tests/deploy/runtime-chroot.sh);
#  3. builds the image with the README's build line (its `docker build` arguments, read from the
#     README's Deploy section, plus --progress=plain for the log and a second tag): the whole
#     Dockerfile, the build stage's compile and ctest included; with CHAINDYN_IMAGE_CLEAN=1 on a
#     clean builder (`docker builder prune -af`: no layer and no ccache mount left from an
#     earlier build, then --no-cache), as a new user's first build. Or, with
#     CHAINDYN_IMAGE_BINARIES=DIR, only the runtime stage around DIR's already tested binaries;
#  4. runs the image configured only by environment on a non-default port with a named volume,
#     and checks: the health check turns healthy, /healthz, a simulation and a frame (PNG), a
#     robot upload and the simulation surviving `docker restart`, a flag winning over its env
#     variable, and `docker stop` ending by SIGTERM (exit 0) within the grace period.
# Removes the containers and volumes it made; keeps the image and the build cache (warm runs).
# Exits 0 with a "SKIP image: <reason>" line when no engine can run here.
#   sudo tests/deploy/image.sh
# Env: CHAINDYN_IMAGE (tag, default chaindyn:ci), CHAINDYN_IMAGE_LOGS (default /tmp/chaindyn-image),
#      CHAINDYN_KEEP_DOCKERD=1 (leave a dockerd this script started running),
#      CHAINDYN_IMAGE_CLEAN=1 (a clean builder: what CI runs),
#      CHAINDYN_IMAGE_TESTS=0 (skip the build stage's ctest),
#      CHAINDYN_IMAGE_BUILD=0 (no build: run the checks on the existing image CHAINDYN_IMAGE),
#      CHAINDYN_IMAGE_BINARIES=build (a portable, -DCHAINDYN_NATIVE=OFF, build folder of this tree
#      made on a bookworm host: its server and mesh converter go into the image; no compile).
set -euo pipefail
cd "$(dirname "$0")/../.."
IMAGE=${CHAINDYN_IMAGE:-chaindyn:ci}
BASE=debian:bookworm-slim
LOGS=${CHAINDYN_IMAGE_LOGS:-/tmp/chaindyn-image}
CACHE=${CHAINDYN_CHROOT_CACHE:-/var/tmp/chaindyn-bookworm-minbase.tar}
GRACE=10             # docker stop -t: the server's shutdown grace (10 s by default)
INNER_PORT=18990     # the port the container is told by CHAINDYN_PORT (not the image's 8080)
mkdir -p "$LOGS"
t0=$(date +%s)
say() { echo "=== image [$(( $(date +%s) - t0 ))s] $*"; }
skip() { echo "SKIP image: $*"; exit 0; }
fail() { echo "FAIL image: $*"; exit 1; }

containers=() volumes=() dockerd_pid="" context=.
cleanup() {
  [[ $context == . ]] || rm -rf "$context"
  for c in "${containers[@]}"; do $DOCKER rm -f "$c" > /dev/null 2>&1 || true; done
  for v in "${volumes[@]}"; do $DOCKER volume rm -f "$v" > /dev/null 2>&1 || true; done
  if [[ -n $dockerd_pid && ${CHAINDYN_KEEP_DOCKERD:-0} != 1 ]]; then
    kill "$dockerd_pid" 2> /dev/null || true
    for _ in $(seq 1 50); do kill -0 "$dockerd_pid" 2> /dev/null || break; sleep 0.2; done
  fi
}
DOCKER=docker
trap cleanup EXIT

# ---- 1. engine ------------------------------------------------------------------------------
[[ $(id -u) -eq 0 ]] || docker info > /dev/null 2>&1 || skip "not root and no usable Docker engine (run: sudo $0)"
if ! command -v dockerd > /dev/null; then
  say "installing docker.io"
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends docker.io tini > "$LOGS/apt.log" 2>&1 \
    || { apt-get update -qq > /dev/null 2>&1 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends docker.io tini > "$LOGS/apt.log" 2>&1; } \
    || { tail -5 "$LOGS/apt.log"; skip "docker.io cannot be installed (apt-get failed, $LOGS/apt.log)"; }
fi
# BuildKit: a CLI with the buildx plugin, or Debian's docker.io 20.10 CLI (BuildKit built in).
# A newer CLI without buildx refuses DOCKER_BUILDKIT=1, so prefer docker.io's /usr/bin/docker then.
if docker buildx version > /dev/null 2>&1; then DOCKER=docker
elif [[ -x /usr/bin/docker ]] && [[ $(/usr/bin/docker version --format '{{.Client.Version}}' 2> /dev/null | cut -d. -f1) -lt 23 ]]; then DOCKER=/usr/bin/docker
elif [[ $(docker version --format '{{.Client.Version}}' 2> /dev/null | cut -d. -f1) -lt 23 ]]; then DOCKER=docker
else fail "no BuildKit: the docker CLI is >= 23 without the buildx plugin (install docker-buildx)"
fi
export DOCKER_BUILDKIT=1
if ! $DOCKER info > /dev/null 2>&1; then
  say "starting dockerd (log $LOGS/dockerd.log)"
  driver=overlay2
  for attempt in 1 2; do
    nice -n 10 dockerd --storage-driver="$driver" > "$LOGS/dockerd.log" 2>&1 &
    dockerd_pid=$!
    for _ in $(seq 1 60); do $DOCKER info > /dev/null 2>&1 && break; kill -0 "$dockerd_pid" 2> /dev/null || break; sleep 0.5; done
    $DOCKER info > /dev/null 2>&1 && break
    kill "$dockerd_pid" 2> /dev/null || true; wait "$dockerd_pid" 2> /dev/null || true; dockerd_pid=""
    [[ $attempt == 1 ]] && { echo "dockerd with overlay2 failed, trying vfs:"; tail -3 "$LOGS/dockerd.log"; driver=vfs; }
  done
  if [[ -z $dockerd_pid ]]; then
    tail -15 "$LOGS/dockerd.log"
    skip "dockerd cannot start in this environment: $(grep -E 'level=(error|fatal)' "$LOGS/dockerd.log" | tail -1 | sed 's/.*msg=//')"
  fi
fi
say "engine: $($DOCKER version --format 'client {{.Client.Version}}, server {{.Server.Version}}'), storage $($DOCKER info --format '{{.Driver}}')"

# ---- 2. base image --------------------------------------------------------------------------
if ! $DOCKER image inspect "$BASE" > /dev/null 2>&1; then
  if timeout 60 $DOCKER pull "$BASE" > "$LOGS/pull.log" 2>&1; then
    say "pulled $BASE"
  else
    say "registry unreachable ($(tail -1 "$LOGS/pull.log")): importing a debootstrapped bookworm as $BASE"
    root=$(mktemp -d /var/tmp/chaindyn-base.XXXXXX)
    if [[ -f $CACHE ]]; then
      tar -C "$root" -xf "$CACHE"
    else
      command -v debootstrap > /dev/null || apt-get install -y -qq --no-install-recommends debootstrap > /dev/null 2>&1 \
        || skip "no base image: registry unreachable and debootstrap cannot be installed"
      mirror=$(awk '/^URIs:/{print $2; exit}' /etc/apt/sources.list.d/debian.sources 2> /dev/null || true)
      debootstrap --variant=minbase bookworm "$root" "${mirror:-http://deb.debian.org/debian}" > "$LOGS/debootstrap.log" 2>&1 \
        || { tail -5 "$LOGS/debootstrap.log"; rm -rf "$root"; skip "no base image: registry and Debian mirror unreachable"; }
      tar -C "$root" -cf "$CACHE" .
    fi
    # What makes the official slim image slim and usable: the host's apt sources (bookworm,
    # -updates, -security), no apt caches kept, no docs/man pages/translations installed.
    if [[ -f /etc/apt/sources.list.d/debian.sources ]]; then
      cp /etc/apt/sources.list.d/debian.sources "$root/etc/apt/sources.list.d/" && rm -f "$root/etc/apt/sources.list"
    fi
    printf '%s\n' 'DPkg::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/*.bin || true"; };' \
      'APT::Update::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/*.bin || true"; };' \
      'Dir::Cache::pkgcache ""; Dir::Cache::srcpkgcache "";' > "$root/etc/apt/apt.conf.d/docker-clean"
    printf '%s\n' 'path-exclude=/usr/share/doc/*' 'path-include=/usr/share/doc/*/copyright' \
      'path-exclude=/usr/share/man/*' 'path-exclude=/usr/share/info/*' 'path-exclude=/usr/share/locale/*' \
      > "$root/etc/dpkg/dpkg.cfg.d/docker"
    find "$root/usr/share/doc" -mindepth 1 -not -name copyright -not -type d -delete 2> /dev/null || true
    rm -rf "$root"/usr/share/man/* "$root"/usr/share/info/* "$root"/usr/share/locale/* "$root"/var/lib/apt/lists/* \
      "$root"/var/cache/apt/*.bin "$root"/var/cache/apt/archives/*.deb
    tar -C "$root" --numeric-owner -c . | $DOCKER import -c 'CMD ["bash"]' - "$BASE" > /dev/null
    rm -rf "$root"
  fi
fi
say "base $BASE: $(( $($DOCKER image inspect -f '{{.Size}}' "$BASE") / 1000000 )) MB"

# ---- 3. build -------------------------------------------------------------------------------
# The README's build line, e.g. `DOCKER_BUILDKIT=1 docker build -t chaindyn .`: its arguments
# between `docker build` and the context `.` are the ones used here.
readme_build=$(awk '/^## Deploy/{d=1} d && /docker build /{sub(/[[:space:]]+#.*/, ""); print; exit}' README.md)
[[ $readme_build =~ ^DOCKER_BUILDKIT=1\ docker\ build\ (.*)\ \.$ ]] \
  || fail "README's Deploy section has no 'DOCKER_BUILDKIT=1 docker build ... .' line (found: '$readme_build')"
read -r -a readme_args <<< "${BASH_REMATCH[1]}"
b0=$(date +%s)
if [[ ${CHAINDYN_IMAGE_BUILD:-1} == 0 ]]; then
  $DOCKER image inspect "$IMAGE" > /dev/null 2>&1 || fail "CHAINDYN_IMAGE_BUILD=0: no image $IMAGE"
  say "not building (CHAINDYN_IMAGE_BUILD=0): the checks run on $IMAGE"
else
  binaries=build build_args=("${readme_args[@]}")
  if [[ -n ${CHAINDYN_IMAGE_BINARIES:-} ]]; then
    bin=$CHAINDYN_IMAGE_BINARIES
    for f in server/chaindyn-server meshconv/chaindyn-meshconv render/chaindyn-renderer; do [[ -x $bin/$f ]] || fail "CHAINDYN_IMAGE_BINARIES: no $bin/$f"; done
    grep -q '^CHAINDYN_NATIVE:BOOL=OFF' "$bin/CMakeCache.txt" || fail "CHAINDYN_IMAGE_BINARIES: $bin is not a portable build (CHAINDYN_NATIVE=OFF)"
    # The context: the tree's tracked files (what .dockerignore lets through) plus prebuilt/.
    context=$(mktemp -d /var/tmp/chaindyn-context.XXXXXX)
    if git rev-parse --git-dir > /dev/null 2>&1; then git ls-files -z | tar --null -T - -c | tar -x -C "$context"
    else tar --exclude='./build*' --exclude=./.git --exclude=./data -c . | tar -x -C "$context"; fi
    mkdir -p "$context/prebuilt"
    cp "$bin/server/chaindyn-server" "$bin/meshconv/chaindyn-meshconv" "$bin/render/chaindyn-renderer" "$context/prebuilt/"
    binaries=prebuilt build_args=()
    say "binaries from $bin (the runtime stage only)"
  fi
  if [[ ${CHAINDYN_IMAGE_CLEAN:-0} == 1 ]]; then
    # Every build cache record goes, the ccache mount's included (--no-cache alone keeps it).
    pruned=$($DOCKER builder prune -af 2>&1) || fail "docker builder prune -af: $pruned"
    say "clean builder: $(tail -1 <<< "$pruned")"
    build_args+=(--no-cache)
  fi
  [[ ${CHAINDYN_IMAGE_TESTS:-1} == 0 ]] && build_args+=(--build-arg CHAINDYN_TESTS=0)
  say "building $IMAGE: DOCKER_BUILDKIT=1 docker build --progress=plain ${build_args[*]} -t $IMAGE $context (log $LOGS/build.log)"
  DOCKER_BUILDKIT=1 $DOCKER build --progress=plain "${build_args[@]}" --build-arg CHAINDYN_BINARIES=$binaries \
    -t "$IMAGE" "$context" > "$LOGS/build.log" 2>&1 \
    || { tail -60 "$LOGS/build.log"; fail "docker build failed after $(( $(date +%s) - b0 ))s ($LOGS/build.log)"; }
  [[ $context == . ]] || rm -rf "$context"
  tests=$(grep -oE '[0-9]+% tests passed, [0-9]+ tests failed out of [0-9]+' "$LOGS/build.log" | tail -1 || true)
  # BuildKit's per-step times: the build stage's package install and its compile + ctest.
  grep -E '^#[0-9]+ DONE [0-9.]+s$' "$LOGS/build.log" > /dev/null && \
    awk '/^#[0-9]+ \[/{n=$1; sub(/^#[0-9]+ /, ""); step[n]=$0} /^#[0-9]+ DONE [0-9.]+s$/ && ($1 in step) && $3+0 >= 20 {print "    " $3 "  " substr(step[$1], 1, 100)}' "$LOGS/build.log" | sort -u
  say "built in $(( $(date +%s) - b0 ))s; build-stage ctest: ${tests:-not run (cached layer or CHAINDYN_IMAGE_TESTS=0)}"
  [[ -n $tests || ${CHAINDYN_IMAGE_TESTS:-1} == 0 || ${CHAINDYN_IMAGE_CLEAN:-0} == 0 || $binaries == prebuilt ]] \
    || fail "a clean build ran no build-stage ctest"
fi
size=$($DOCKER image inspect -f '{{.Size}}' "$IMAGE")
say "image $IMAGE: $(( size / 1000000 )) MB"
$DOCKER history --format '{{.Size}}\t{{.CreatedBy}}' "$IMAGE" | cut -c1-120 | head -12

# ---- 4. run ---------------------------------------------------------------------------------
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
json() { python3 -c "import json,sys; d=json.load(sys.stdin); print($1)"; }
HOSTPORT=$(free_port)
VOL=chaindyn-image-test-$$
NAME=chaindyn-image-test-$$
volumes+=("$VOL"); containers+=("$NAME")
$DOCKER volume create "$VOL" > /dev/null
# Only environment: the image's ENV says port 8080; the container must listen on INNER_PORT.
$DOCKER run -d --name "$NAME" -p "127.0.0.1:$HOSTPORT:$INNER_PORT" -v "$VOL:/var/lib/chaindyn/data" \
  -e CHAINDYN_PORT=$INNER_PORT -e CHAINDYN_THREADS=16 -e CHAINDYN_RESULT_TTL=3600 "$IMAGE" > /dev/null
U=http://127.0.0.1:$HOSTPORT
wait_healthy() {  # the image's HEALTHCHECK (interval 10 s) must report healthy on INNER_PORT
  local s=""
  for _ in $(seq 1 60); do
    s=$($DOCKER inspect -f '{{.State.Health.Status}}' "$NAME")
    [[ $s == healthy ]] && return 0
    [[ $($DOCKER inspect -f '{{.State.Running}}' "$NAME") == true ]] || break
    sleep 1
  done
  $DOCKER logs "$NAME" 2>&1 | tail -20
  fail "container not healthy (health: $s): $($DOCKER inspect -f '{{json .State.Health}}' "$NAME" | cut -c1-400)"
}
wait_healthy
say "healthy on CHAINDYN_PORT=$INNER_PORT: $($DOCKER logs "$NAME" 2>&1 | grep -m1 'listening on')"
[[ $($DOCKER logs "$NAME" 2>&1) =~ listening\ on\ [^[:space:]]*:$INNER_PORT[^0-9] ]] || fail "the server does not say it listens on $INNER_PORT"
[[ $(curl -fsS "$U/healthz" | json 'd["status"]') == ok ]] || fail "/healthz"
[[ $($DOCKER exec "$NAME" id -u) == 10001 ]] || fail "the server does not run as uid 10001"

sim=$(curl -fsS -X POST "$U/simulate" -H 'Content-Type: application/json' \
  -d '{"robot":"planar_2r","q0":[0.3,-0.2],"qd0":[0,0],"dt":0.001,"steps":500,"integrator":"rk4","render":{"fps":10,"width":160,"height":120}}') \
  || fail "POST /simulate"
id=$(echo "$sim" | json 'd["id"]')
[[ $(echo "$sim" | json 'len(d["q"])') -ge 500 ]] || fail "simulation has fewer than 500 states"
curl -fsS -o "$LOGS/frame0.png" "$U/simulations/$id/frames/0.png" || fail "GET frame 0"
[[ $(head -c 8 "$LOGS/frame0.png" | od -An -tx1 | tr -d ' \n') == 89504e470d0a1a0a ]] || fail "frame 0 is not a PNG"
say "simulation $id and its frame 0 ($(stat -c %s "$LOGS/frame0.png") bytes PNG)"

curl -fsS -X POST "$U/robots?name=image_arm" -H 'Content-Type: application/xml' \
  --data-binary @robots/planar_2r/planar_2r.urdf -o /dev/null || fail "robot upload"
$DOCKER restart -t "$GRACE" "$NAME" > /dev/null
wait_healthy
[[ $(curl -fsS "$U/robots/image_arm" | json 'd["source"]') == uploaded ]] || fail "uploaded robot lost in the restart"
tau=$(curl -fsS -X POST "$U/inverse-dynamics" -H 'Content-Type: application/json' \
  -d '{"robot":"image_arm","q":[0,0],"qd":[0,0],"qdd":[0,0]}' | json 'd["tau"]') || fail "restarted server cannot use the upload"
curl -fsS -o /dev/null "$U/simulations/$id" || fail "simulation $id lost in the restart"
say "after docker restart: robot image_arm (tau $tau) and simulation $id are still there (volume $VOL)"

# A flag after the image name wins over its environment variable.
FLAGNAME=chaindyn-image-flag-$$
containers+=("$FLAGNAME")
FLAGPORT=$(free_port)
$DOCKER run -d --name "$FLAGNAME" -p "127.0.0.1:$FLAGPORT:18991" -e CHAINDYN_PORT=$INNER_PORT "$IMAGE" --port 18991 > /dev/null
for _ in $(seq 1 100); do curl -fsS -o /dev/null "http://127.0.0.1:$FLAGPORT/healthz" 2> /dev/null && break; sleep 0.2; done
curl -fsS -o /dev/null "http://127.0.0.1:$FLAGPORT/healthz" \
  || { $DOCKER logs "$FLAGNAME" 2>&1 | tail -5; fail "--port 18991 did not win over CHAINDYN_PORT=$INNER_PORT"; }
$DOCKER rm -f "$FLAGNAME" > /dev/null
say "flag --port 18991 wins over CHAINDYN_PORT=$INNER_PORT"

# docker stop: SIGTERM to PID 1 (tini -> server); must exit by itself (0), not by SIGKILL (137).
s0=$(date +%s.%N)
$DOCKER stop -t "$GRACE" "$NAME" > /dev/null
stop_s=$(python3 -c "print(f'{$(date +%s.%N) - $s0:.2f}')")
code=$($DOCKER inspect -f '{{.State.ExitCode}}' "$NAME")
$DOCKER logs "$NAME" 2>&1 | tail -3
[[ $code == 0 ]] || fail "docker stop: exit code $code after ${stop_s}s (137 = killed after the ${GRACE}s grace)"
python3 -c "import sys; sys.exit(0 if $stop_s < $GRACE else 1)" || fail "docker stop took ${stop_s}s (grace ${GRACE}s)"
say "docker stop: exit 0 after ${stop_s}s (grace ${GRACE}s)"
echo "PASS image: $IMAGE ($(( size / 1000000 )) MB) configured by env, healthy, serves, keeps its volume, stops on SIGTERM"
