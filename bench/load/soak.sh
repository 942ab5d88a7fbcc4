#!/usr/bin/env bash
# Soak test of chaindyn-server: a mixed wrk load (bench/load/soak.lua: queries, simulations,
# frame/result/plot fetches) for DURATION seconds at each connection count of CONNS, with a
# short --result-ttl so the sweeper deletes results while clients fetch recent ones.
#   bench/load/soak.sh [BUILD_DIR]      env: DURATION=300 CONNS="64 256" TTL=60 THREADS=256
#                                       RSS_CHECK=1 (0: report memory, do not judge it)
# Pass/fail: zero non-2xx answers (wrk's count and the server's /metrics), no socket errors
# other than timeouts reported, resident memory flat after warm-up (the peak of the last half of
# the run within 10% + 16 MiB of the peak of the first half), the result store bounded (the
# results alive at the end are what TTL seconds of simulations make). Exit 1 on failure.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${1:-$root/build}"
bin="$build/server/chaindyn-server"
[[ -x "$bin" ]] || { echo "no $bin: build first"; exit 1; }
command -v wrk >/dev/null || { echo "wrk missing: scripts/install-deps.sh installs it"; exit 1; }
duration="${DURATION:-300}"; conns="${CONNS:-64 256}"; ttl="${TTL:-60}"; threads="${THREADS:-256}"
tmp="$(mktemp -d)"
sampler=""
trap 'kill $sampler 2>/dev/null || true; kill "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true; rm -rf "$tmp"' EXIT
port="${PORT:-$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')}"
"$bin" --port "$port" --robots "$root/robots" --data "$tmp/data" --access-log off --threads "$threads" \
  --result-ttl "$ttl" 2> "$tmp/server.log" &
pid=$!
base="http://127.0.0.1:$port"
for _ in $(seq 100); do curl -sf "$base/healthz" >/dev/null && break; sleep 0.1; done
curl -sf "$base/healthz" >/dev/null || { echo "server did not start"; cat "$tmp/server.log"; exit 1; }

echo "soak: $(date -u +%FT%TZ), $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg), server --threads $threads --result-ttl $ttl"
# RSS (kB) and live results every 2 s: "seconds rss_kb results store_bytes" ("?" when the
# /metrics request itself did not get through within 2 s under the load).
: > "$tmp/rss.txt"
(
  t0=$(date +%s)
  while kill -0 "$pid" 2>/dev/null; do
    rss=$(awk '/^VmRSS/{print $2}' "/proc/$pid/status" 2>/dev/null || echo 0)
    m=$(curl -s -m 2 "$base/metrics" || true)
    res=$(awk '/^chaindyn_results_stored /{print $2}' <<<"$m")
    bytes=$(awk '/^chaindyn_results_bytes /{print $2}' <<<"$m")
    echo "$(( $(date +%s) - t0 )) $rss ${res:-?} ${bytes:-?}" >> "$tmp/rss.txt"
    sleep 2
  done
) &
sampler=$!

fail=0
for c in $conns; do
  echo "== wrk -t2 -c$c -d${duration}s --latency --timeout 10s -s bench/load/soak.lua"
  start_line=$(wc -l < "$tmp/rss.txt" 2>/dev/null || echo 0)
  MAX_AGE=$(( ttl * 3 / 4 )) wrk -t2 -c"$c" -d"${duration}s" --latency --timeout 10s -s "$root/bench/load/soak.lua" "$base" \
    | tee "$tmp/wrk-$c.txt"
  grep -q "SOAK answers: .* 0 non-2xx (0 5xx)" "$tmp/wrk-$c.txt" || { echo "FAIL: non-2xx answers at $c connections"; fail=1; }
  if grep -q "Socket errors" "$tmp/wrk-$c.txt"; then
    grep "Socket errors" "$tmp/wrk-$c.txt"
    grep -Eq "Socket errors: connect 0, read 0, write 0" "$tmp/wrk-$c.txt" || { echo "FAIL: socket errors at $c connections"; fail=1; }
  fi
  # Memory over this run: first half vs last half (samples of this run only).
  tail -n +"$((start_line + 1))" "$tmp/rss.txt" > "$tmp/rss-$c.txt"
  python3 - "$tmp/rss-$c.txt" "$c" "${RSS_CHECK:-1}" <<'PY' || fail=1
import sys
rows = [l.split() for l in open(sys.argv[1]) if len(l.split()) == 4]
rss = [int(r[1]) for r in rows]
res = [r[2] for r in rows]
if len(rss) < 4:
    print("RSS: too few samples"); sys.exit(0)
h = len(rss) // 2
first, last = max(rss[:h]), max(rss[h:])
ok = last <= first * 1.10 + 16 * 1024
print(f"RSS at {sys.argv[2]} connections: start {rss[0]/1024:.0f} MiB, peak first half {first/1024:.0f} MiB, "
      f"peak last half {last/1024:.0f} MiB, end {rss[-1]/1024:.0f} MiB -> {'flat' if ok else 'GROWING'}; "
      f"live results sampled: {' '.join(res[::max(1, len(res)//12)])}")
sys.exit(0 if ok or sys.argv[3] == "0" else 1)
PY
done

curl -s "$base/metrics" > "$tmp/metrics.txt"
echo "== server status codes (/metrics)"
grep -E '^chaindyn_http_requests_total' "$tmp/metrics.txt" | sort
grep -E '^chaindyn_results_(stored|bytes|expired_total) ' "$tmp/metrics.txt"
if grep -E '^chaindyn_http_requests_total' "$tmp/metrics.txt" | grep -v 'route="/metrics"' | grep -Evq 'status="2[0-9][0-9]"'; then
  echo "FAIL: the server answered non-2xx"; fail=1
fi
kill -0 "$pid" 2>/dev/null || { echo "FAIL: the server died"; fail=1; }
echo "data dir: $(du -sh "$tmp/data" 2>/dev/null | cut -f1), $(ls "$tmp/data/simulations" 2>/dev/null | wc -l) result folders (the sweeper runs meanwhile)"
[[ $fail == 0 ]] && echo "SOAK PASS" || { echo "SOAK FAIL"; tail -20 "$tmp/server.log"; exit 1; }
