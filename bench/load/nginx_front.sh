#!/usr/bin/env bash
# nginx in front of one running chaindyn-server, for load runs through a proxy (docs/load.md):
#   bench/load/nginx_front.sh UPSTREAM_PORT LISTEN_PORT [CPU]     starts nginx (pinned to CPU)
#   bench/load/nginx_front.sh stop LISTEN_PORT                     stops it
# One worker process, keep-alive connections to the server (as deploy/nginx.conf), no access
# log, no per-client connection limit (the load generator is one client). Files in
# /tmp/chaindyn-nginx-LISTEN_PORT/.
set -euo pipefail
if [[ ${1:-} == stop ]]; then
  dir=/tmp/chaindyn-nginx-$2
  [[ -f $dir/nginx.pid ]] && kill "$(cat "$dir/nginx.pid")" 2> /dev/null || true
  exit 0
fi
upstream=${1:?usage: nginx_front.sh UPSTREAM_PORT LISTEN_PORT [CPU]}
listen=${2:?usage: nginx_front.sh UPSTREAM_PORT LISTEN_PORT [CPU]}
cpu=${3:-}
nginx=$(command -v nginx || echo /usr/sbin/nginx)
dir=/tmp/chaindyn-nginx-$listen
mkdir -p "$dir"
cat > "$dir/nginx.conf" << NGINX
worker_processes 1;
pid $dir/nginx.pid;
error_log $dir/error.log warn;
events { worker_connections 4096; }
http {
  access_log off;
  client_body_temp_path $dir/body;
  proxy_temp_path $dir/proxy;
  fastcgi_temp_path $dir/fastcgi;
  uwsgi_temp_path $dir/uwsgi;
  scgi_temp_path $dir/scgi;
  client_max_body_size 64m;
  upstream chaindyn {
    server 127.0.0.1:$upstream;
    keepalive 64;
  }
  server {
    listen 127.0.0.1:$listen;
    location / {
      proxy_pass http://chaindyn;
      proxy_http_version 1.1;
      proxy_set_header Connection "";
      proxy_set_header X-Forwarded-For \$proxy_add_x_forwarded_for;
    }
  }
}
NGINX
if [[ -n $cpu ]]; then taskset -c "$cpu" "$nginx" -c "$dir/nginx.conf" -p "$dir"; else "$nginx" -c "$dir/nginx.conf" -p "$dir"; fi
for _ in $(seq 50); do
  curl -fsS "http://127.0.0.1:$listen/healthz" > /dev/null 2>&1 && exit 0
  sleep 0.1
done
echo "nginx_front: nginx on :$listen does not answer (see $dir/error.log)" >&2
exit 1
