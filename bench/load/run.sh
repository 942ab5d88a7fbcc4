#!/usr/bin/env bash
# Load test of chaindyn-server with wrk (Debian's), results written to docs/load.md.
#   bench/load/run.sh [BUILD_DIR]        (default build/)
# Starts its own server on a free port with the bundled robots, runs:
#   1. wrk: single-state POST /inverse-dynamics, Panda, 64 connections, 2 threads, 15 s
#   2. 10,000-state batch POST /inverse-dynamics (JSON and CBOR), 20 runs each (median, p90)
#   3. POST /simulate, 10 s at 1 kHz RK4 (10,000 steps), Panda, whole JSON trajectory (median)
# and stops the server. The machine has 2 cores shared by wrk and the server.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${1:-$root/build}"
bin="$build/server/chaindyn-server"
[[ -x "$bin" ]] || { echo "no $bin: build first"; exit 1; }
command -v wrk >/dev/null || { echo "wrk missing: scripts/install-deps.sh installs it"; exit 1; }
tmp="$(mktemp -d)"
trap 'kill "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true; rm -rf "$tmp"' EXIT
port="${PORT:-18089}"
"$bin" --port "$port" --robots "$root/robots" --data "$tmp/data" --access-log off --threads 64 \
  2> "$tmp/server.log" &
pid=$!
for _ in $(seq 100); do curl -sf "http://127.0.0.1:$port/healthz" >/dev/null && break; sleep 0.1; done
base="http://127.0.0.1:$port"

load_before="$(cut -d' ' -f1-3 /proc/loadavg)"
echo "== wrk single-state inverse dynamics (load average before: $load_before)"
wrk -t2 -c64 -d15s --latency -s "$root/bench/load/id_single.lua" "$base" | tee "$tmp/wrk.txt"

echo "== batch and simulate timings"
python3 "$root/bench/load/timings.py" "$base" | tee "$tmp/timings.txt"

curl -s "$base/metrics" | grep -E '^chaindyn_http_requests_total' > "$tmp/metrics.txt" || true
{
  echo "# Load measurements"
  echo
  echo "Produced by \`bench/load/run.sh\` on $(date -u +%Y-%m-%d) ($(nproc) cores, $(uname -m), loopback;"
  echo "wrk and the server share the cores; the server runs with --threads 64 --access-log off)."
  echo "Load average of the machine when the run started: $load_before (1/5/15 min). A load above the"
  echo "core count means other processes shared the CPU and the numbers below are pessimistic."
  echo "Re-run it to refresh this file. Goals: >= 30,000 req/s single-state with p99 <= 5 ms at"
  echo "64 connections; 10,000-state batch <= 30 ms (JSON) and <= 10 ms (CBOR); 10 s at 1 kHz RK4"
  echo "Panda simulation <= 40 ms including the JSON. Zero non-2xx."
  echo
  echo "## 1. Single-state POST /inverse-dynamics, Panda (9 joints)"
  echo
  echo '```'
  echo "wrk -t2 -c64 -d15s --latency -s bench/load/id_single.lua http://127.0.0.1:$port"
  cat "$tmp/wrk.txt"
  echo '```'
  echo
  echo "## 2-3. Batch and simulation (client: bench/load/timings.py, one connection, keep-alive)"
  echo
  echo '```'
  cat "$tmp/timings.txt"
  echo '```'
  echo
  echo "## Status codes seen by the server during the run (/metrics)"
  echo
  echo '```'
  cat "$tmp/metrics.txt"
  echo '```'
} > "$root/docs/load.md"
echo "wrote docs/load.md"
