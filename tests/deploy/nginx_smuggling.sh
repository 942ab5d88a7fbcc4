#!/usr/bin/env bash
# Requests hidden in bodies, through deploy/nginx.conf (upstream keep-alive) in front of one
# replica:
#   tests/deploy/nginx_smuggling.sh [build-dir]
# An attacker sends requests that httplib answers before the server's screening (an unparsable
# Range: 416; a request line over 8 KiB: 414) or whose body a route leaves unread (a GET's), each
# with a body that is itself a request ("GET /robots/SMUGGLED ..."). Between them, other clients
# ask for /healthz and /robots/planar_2r. Every answer must be its own request's (nginx reuses
# the upstream connection the attacker used: one worker process), and the replica must never
# run a hidden request (its access log).
set -euo pipefail
cd "$(dirname "$0")/../.."
BUILD=${1:-build}
SERVER=$BUILD/server/chaindyn-server
[[ -x $SERVER ]] || { echo "no $SERVER"; exit 1; }
NGINX=$(command -v nginx || echo /usr/sbin/nginx)
[[ -x $NGINX ]] || { echo "nginx not installed"; exit 1; }

WORK=$(mktemp -d /tmp/chaindyn-smuggle.XXXXXX)
mkdir -p "$WORK/nginx"
pid=
cleanup() {
  [[ -n $pid ]] && kill "$pid" 2>/dev/null || true
  [[ -f $WORK/nginx/nginx.pid ]] && kill "$(cat "$WORK/nginx/nginx.pid")" 2>/dev/null || true
  wait 2>/dev/null || true
  rm -rf "$WORK"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; tail -20 "$WORK/server.log" "$WORK/nginx/error.log" 2>/dev/null; exit 1; }
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
PS=$(free_port); PN=$(free_port)

"$SERVER" --host 127.0.0.1 --port "$PS" --robots robots --data "$WORK/data" --threads 8 \
  --access-log "$WORK/access.log" > "$WORK/server.log" 2>&1 &
pid=$!
for _ in $(seq 1 100); do curl -fsS -o /dev/null "http://127.0.0.1:$PS/healthz" 2>/dev/null && break; sleep 0.1; done

# deploy/nginx.conf as shipped, with the upstream and the listen address on loopback, one worker
# (so that the next request reuses the attacker's upstream connection) and writable temp paths.
sed -e "s|server chaindyn:8080|server 127.0.0.1:$PS|" -e "s|listen 80;|listen 127.0.0.1:$PN;|" \
    -e "s|^worker_processes auto;|worker_processes 1; pid $WORK/nginx/nginx.pid; error_log $WORK/nginx/error.log warn;|" \
    -e "s|^http {|http {\n  access_log off;\n  client_body_temp_path $WORK/nginx/body;\n  proxy_temp_path $WORK/nginx/proxy;\n  fastcgi_temp_path $WORK/nginx/fastcgi;\n  uwsgi_temp_path $WORK/nginx/uwsgi;\n  scgi_temp_path $WORK/nginx/scgi;|" \
    deploy/nginx.conf > "$WORK/nginx/nginx.conf"
grep -q "keepalive" "$WORK/nginx/nginx.conf" || fail "deploy/nginx.conf keeps no upstream connections alive"
"$NGINX" -c "$WORK/nginx/nginx.conf" -p "$WORK/nginx" || fail "nginx did not start"
for _ in $(seq 1 100); do curl -fsS -o /dev/null "http://127.0.0.1:$PN/healthz" 2>/dev/null && break; sleep 0.1; done

python3 - "$PN" <<'PY' || fail "an answer went to the wrong client"
import json, socket, sys
port = int(sys.argv[1])
hidden = b"GET /robots/SMUGGLED HTTP/1.1\r\nHost: x\r\nX-Forwarded-For: 6.6.6.6\r\n\r\n"

def exchange(request):
    s = socket.create_connection(("127.0.0.1", port), timeout=10)
    s.sendall(request)
    data = b""
    while b"\r\n\r\n" not in data:
        chunk = s.recv(65536)
        if not chunk:
            break
        data += chunk
    head, _, body = data.partition(b"\r\n\r\n")
    length = 0
    for line in head.split(b"\r\n")[1:]:
        name, _, value = line.partition(b":")
        if name.strip().lower() == b"content-length":
            length = int(value)
    while len(body) < length:
        chunk = s.recv(65536)
        if not chunk:
            break
        body += chunk
    s.close()
    return int(head.split(b" ")[1]) if head else 0, body

def post(path, headers, body):
    return (b"POST " + path + b" HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n" + headers +
            b"Content-Length: " + str(len(body)).encode() + b"\r\n\r\n" + body)

attacks = [
    (post(b"/inverse-dynamics", b"Range: bytes=x\r\n", hidden), 416),
    (post(b"/inverse-dynamics?x=" + b"a" * 9000, b"", hidden), 414),
    (b"GET /healthz HTTP/1.1\r\nHost: x\r\nContent-Length: " + str(len(hidden)).encode() + b"\r\n\r\n" + hidden, 200),
]
wrong = 0
for round in range(20):
    for attack, want in attacks:
        status, _ = exchange(attack)
        if status not in (want, 400, 413, 414):  # nginx may answer a long line itself
            print("attack answered", status, "wanted", want)
            wrong += 1
        status, body = exchange(b"GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n")
        if status != 200 or b'"status"' not in body:
            print("a /healthz got", status, body[:120])
            wrong += 1
        status, body = exchange(b"GET /robots/planar_2r HTTP/1.1\r\nHost: x\r\n\r\n")
        if status != 200 or json.loads(body).get("name") != "planar_2r":
            print("a /robots/planar_2r got", status, body[:120])
            wrong += 1
print("rounds: 20 x 3 attacks, wrong answers:", wrong)
sys.exit(1 if wrong else 0)
PY
sleep 0.3
if grep -q SMUGGLED "$WORK/access.log"; then grep SMUGGLED "$WORK/access.log" | head -3; fail "a hidden request ran"; fi
echo "ok: no hidden request ran; every answer went to its own client through deploy/nginx.conf"
echo "PASS nginx_smuggling"
