#!/usr/bin/env bash
# Two chaindyn-server replicas on one data dir behind a real nginx on loopback.
#   tests/deploy/multi_replica.sh [build-dir]
# Proves: a simulation created through replica A is fetched (frames, plot) through replica B;
# a robot uploaded through A is used through B; kill -9 of one replica under load leaves the
# other serving through nginx, and every acknowledged upload/simulation is still there.
set -euo pipefail
cd "$(dirname "$0")/../.."
BUILD=${1:-build}
SERVER=$BUILD/server/chaindyn-server
[[ -x $SERVER ]] || { echo "no $SERVER"; exit 1; }
command -v nginx >/dev/null || [[ -x /usr/sbin/nginx ]] || { echo "nginx not installed"; exit 1; }
NGINX=$(command -v nginx || echo /usr/sbin/nginx)

WORK=$(mktemp -d /tmp/chaindyn-deploy.XXXXXX)
DATA=$WORK/data; mkdir -p "$DATA" "$WORK/nginx"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  [[ -f $WORK/nginx/nginx.pid ]] && kill "$(cat "$WORK/nginx/nginx.pid")" 2>/dev/null || true
  wait 2>/dev/null || true
  rm -rf "$WORK"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; for f in "$WORK"/*.log; do echo "--- $f"; tail -20 "$f"; done; exit 1; }

free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
PA=$(free_port); PB=$(free_port); PN=$(free_port)

# --max-robots 0: the load below uploads more robots than one client's default share (32),
# all from nginx's address; the shares have their own tests (tests/api/robots_test.cpp).
start_replica() {  # name port
  "$SERVER" --host 127.0.0.1 --port "$2" --robots robots --package-path robots --data "$DATA" \
    --threads 16 --max-robots 0 > "$WORK/$1.log" 2>&1 &
  pids+=($!)
  echo $! > "$WORK/$1.pid"
}
wait_http() {  # url
  for _ in $(seq 1 100); do curl -fsS -o /dev/null "$1" 2>/dev/null && return 0; sleep 0.1; done
  fail "$1 never answered"
}
start_replica a "$PA"
start_replica b "$PB"
wait_http "http://127.0.0.1:$PA/healthz"
wait_http "http://127.0.0.1:$PB/healthz"

cat > "$WORK/nginx/nginx.conf" <<NGINX
worker_processes 1;
pid $WORK/nginx/nginx.pid;
error_log $WORK/nginx/error.log warn;
events { worker_connections 1024; }
http {
  access_log off;
  client_body_temp_path $WORK/nginx/body;
  proxy_temp_path $WORK/nginx/proxy;
  fastcgi_temp_path $WORK/nginx/fastcgi;
  uwsgi_temp_path $WORK/nginx/uwsgi;
  scgi_temp_path $WORK/nginx/scgi;
  client_max_body_size 64m;
  upstream chaindyn {
    server 127.0.0.1:$PA max_fails=1 fail_timeout=10s;
    server 127.0.0.1:$PB max_fails=1 fail_timeout=10s;
    keepalive 16;
  }
  server {
    listen 127.0.0.1:$PN;
    location / {
      proxy_pass http://chaindyn;
      proxy_http_version 1.1;
      proxy_set_header Connection "";
      proxy_next_upstream error timeout http_502 http_503 non_idempotent;
      proxy_connect_timeout 1s;
    }
  }
}
NGINX
"$NGINX" -c "$WORK/nginx/nginx.conf" -p "$WORK/nginx" || fail "nginx did not start"
wait_http "http://127.0.0.1:$PN/healthz"
A=http://127.0.0.1:$PA; B=http://127.0.0.1:$PB; N=http://127.0.0.1:$PN
json() { python3 -c "import json,sys; d=json.load(sys.stdin); print(eval(sys.argv[1], {'d': d}))" "$1"; }

# 1. Simulation through A, its frames and plot through B.
sim=$(curl -fsS -X POST "$A/simulate" -H 'Content-Type: application/json' \
  -d '{"robot":"planar_2r","q0":[0.3,-0.2],"qd0":[0,0],"dt":0.001,"steps":500,"integrator":"rk4","render":{"fps":10,"width":160,"height":120}}') \
  || fail "simulate on A"
id=$(echo "$sim" | json 'd["id"]')
nframes=$(echo "$sim" | json 'len(d["frames"])')
[[ $nframes -ge 2 ]] || fail "expected frames, got $nframes"
curl -fsS "$B/simulations/$id" | json 'len(d["q"])' > /dev/null || fail "B cannot read simulation $id"
curl -fsS -o "$WORK/f0.png" "$B/simulations/$id/frames/0.png" || fail "B cannot render frame 0"
[[ $(head -c 8 "$WORK/f0.png" | od -An -tx1 | tr -d ' \n') == 89504e470d0a1a0a ]] || fail "frame 0 is not a PNG"
svg=$(curl -fsS "$B/simulations/$id/plot.svg") || fail "B cannot draw the plot"
[[ $svg == *"<svg"* ]] || fail "plot.svg is not an SVG"
echo "ok: simulation $id created on A, frames and plot served by B"

# 2. Robot uploaded through A, used through B.
curl -fsS -X POST "$A/robots?name=deploy_arm" -H 'Content-Type: application/xml' \
  --data-binary @robots/planar_2r/planar_2r.urdf -o /dev/null || fail "upload on A"
tau=$(curl -fsS -X POST "$B/inverse-dynamics" -H 'Content-Type: application/json' \
  -d '{"robot":"deploy_arm","q":[0,0],"qd":[0,0],"qdd":[0,0]}' | json 'd["tau"]') || fail "B cannot use the upload"
echo "ok: robot uploaded on A, used on B: tau=$tau"

# 3. Concurrent load through nginx (4 clients); kill -9 replica A while it runs. Every write
#    that was acknowledged must survive, and nginx must route around the dead replica.
worker() {  # id -> appends "sim ID" / "robot NAME" to acked.$1, failures to errors.$1
  local w=$1 k out code body
  : > "$WORK/acked.$w"; : > "$WORK/errors.$w"
  for k in $(seq 1 24); do
    case $(( k % 3 )) in
      0) out=$(curl -sS -X POST "$N/simulate" -H 'Content-Type: application/json' \
           -d '{"robot":"planar_2r","q0":[0.1,0.1],"qd0":[0,0],"dt":0.01,"steps":50}' -w '\n%{http_code}') || out=$'\n000'
         code=${out##*$'\n'}; body=${out%$'\n'*}
         if [[ $code == 200 || $code == 201 ]]; then echo "sim $(echo "$body" | json 'd["id"]')" >> "$WORK/acked.$w"
         else echo "simulate $code" >> "$WORK/errors.$w"; fi ;;
      1) code=$(curl -sS -o /dev/null -w '%{http_code}' -X POST "$N/robots?name=load_${w}_$k" \
           -H 'Content-Type: application/xml' --data-binary @robots/planar_2r/planar_2r.urdf) || code=000
         if [[ $code == 200 || $code == 201 ]]; then echo "robot load_${w}_$k" >> "$WORK/acked.$w"
         else echo "upload $code" >> "$WORK/errors.$w"; fi ;;
      2) code=$(curl -sS -o /dev/null -w '%{http_code}' -X POST "$N/inverse-dynamics" -H 'Content-Type: application/json' \
           -d '{"robot":"planar_2r","q":[0.2,0.1],"qd":[0,0],"qdd":[0,0]}') || code=000
         [[ $code == 200 ]] || echo "inverse-dynamics $code" >> "$WORK/errors.$w" ;;
    esac
  done
}
wpids=()
for w in 1 2 3 4; do worker "$w" & wpids+=($!); done
sleep 0.5
kill -9 "$(cat "$WORK/a.pid")"; echo "killed replica A (kill -9) under load"
for p in "${wpids[@]}"; do wait "$p"; done
cat "$WORK"/acked.* > "$WORK/acked.txt"; acked=$WORK/acked.txt
errors=$(cat "$WORK"/errors.* | wc -l)
echo "requests through nginx: 96, failed: $errors"
[[ $errors -eq 0 ]] || { cat "$WORK"/errors.*; fail "$errors requests failed through nginx after one replica died"; }
while read -r kind name; do
  case $kind in
    sim) curl -fsS -o /dev/null "$B/simulations/$name" || fail "acknowledged simulation $name lost" ;;
    robot) curl -fsS -o /dev/null "$B/robots/$name" || fail "acknowledged robot $name lost" ;;
  esac
done < "$acked"
echo "ok: $(wc -l < "$acked") acknowledged writes all readable from B after A was killed"

# 4. Restart A on the same data dir: it serves everything too.
start_replica a "$PA"
wait_http "$A/healthz"
while read -r kind name; do
  case $kind in
    sim) curl -fsS -o /dev/null "$A/simulations/$name" || fail "restarted A lacks simulation $name" ;;
    robot) curl -fsS -o /dev/null "$A/robots/$name" || fail "restarted A lacks robot $name" ;;
  esac
done < "$acked"
echo "ok: restarted replica serves every acknowledged write"
echo "PASS multi_replica"
