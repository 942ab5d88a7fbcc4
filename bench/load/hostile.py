#!/usr/bin/env python3
"""Hostile connections beside /healthz: idle, slowloris (1 byte/s) or slow readers.

  bench/load/hostile.py HOST PORT KIND N [PID] [REQUESTS]
KIND: idle | slowloris | slowbody | slowread. Opens N such connections from 127.0.0.1, then
times GET /healthz and a small query (GET /robots) on fresh connections from 127.0.0.2, and
prints RSS of PID before, during and after.
  slowloris: a header that never ends, 1 byte/s;
  slowbody:  a complete header announcing a 100 KB body, then 1 byte/s of it;
  slowread:  REQUESTS (default 200) pipelined GET /openapi.json (~80 KB answers each), never
             read, a 4 KiB receive buffer: far more than the socket buffers hold, so the
             connection's worker stays blocked in a write.
"""
import socket, sys, time, threading

host, port, kind, n = sys.argv[1], int(sys.argv[2]), sys.argv[3], int(sys.argv[4])
pid = sys.argv[5] if len(sys.argv) > 5 and sys.argv[5] != "-" else None
requests = int(sys.argv[6]) if len(sys.argv) > 6 else 200

def rss():
    if not pid: return "-"
    for line in open(f"/proc/{pid}/status"):
        if line.startswith("VmRSS"): return line.split()[1] + " kB"

def timed_get(path):
    t = time.monotonic()
    # From another loopback address: the probe is a different client from the attacker.
    s = socket.create_connection((host, port), timeout=30, source_address=("127.0.0.2", 0))
    s.sendall(f"GET {path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n".encode())
    data = b""
    while True:
        b = s.recv(65536)
        if not b: break
        data += b
    s.close()
    return time.monotonic() - t, data.split(b"\r\n", 1)[0].decode(errors="replace")

socks = []
stop = False
def drip():
    i = 0
    while not stop:
        for s in list(socks):
            try: s.send(b" " if kind == "slowbody" else b"X-a: b\r\n"[i % 8:i % 8 + 1])
            except OSError: pass
        i += 1
        time.sleep(1)

print(f"{kind} x{n}: RSS before {rss()}")
for i in range(n):
    s = socket.create_connection((host, port))
    if kind == "slowloris": s.send(b"GET /healthz HTTP/1.1\r\nHost: x\r\n")
    if kind == "slowbody":
        s.send(b"POST /forward-kinematics HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
               b"Content-Length: 100000\r\n\r\n{")
    if kind == "slowread":
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        s.send(b"GET /openapi.json HTTP/1.1\r\nHost: x\r\n\r\n" * requests)
    socks.append(s)
if kind in ("slowloris", "slowbody"): threading.Thread(target=drip, daemon=True).start()
time.sleep(2)
for path in ["/healthz", "/robots", "/healthz"]:
    try:
        dt, status = timed_get(path)
        print(f"  GET {path}: {dt*1000:.1f} ms  {status}")
    except OSError as e:
        print(f"  GET {path}: no answer within 30 s ({e})")
print(f"  RSS during {rss()}")
stop = True
for s in socks: s.close()
time.sleep(1)
print(f"  RSS after close {rss()}")
