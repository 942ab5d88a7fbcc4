#!/usr/bin/env python3
"""Hostile connections beside /healthz: idle, slowloris (1 byte/s) or slow readers.

  bench/load/hostile.py HOST PORT KIND N [PID]
KIND: idle | slowloris | slowread. Opens N such connections, then times GET /healthz and a
small query (GET /robots) on fresh connections, and prints RSS of PID before and after.
"""
import socket, sys, time, threading

host, port, kind, n = sys.argv[1], int(sys.argv[2]), sys.argv[3], int(sys.argv[4])
pid = sys.argv[5] if len(sys.argv) > 5 else None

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
            try: s.send(b"X-a: b\r\n"[i % 8:i % 8 + 1])
            except OSError: pass
        i += 1
        time.sleep(1)

print(f"{kind} x{n}: RSS before {rss()}")
for i in range(n):
    s = socket.create_connection((host, port))
    if kind == "slowloris": s.send(b"GET /healthz HTTP/1.1\r\nHost: x\r\n")
    if kind == "slowread":
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        s.send(b"GET /openapi.json HTTP/1.1\r\nHost: x\r\n\r\n" * 20)
    socks.append(s)
if kind == "slowloris": threading.Thread(target=drip, daemon=True).start()
time.sleep(2)
for path in ["/healthz", "/robots", "/healthz"]:
    dt, status = timed_get(path)
    print(f"  GET {path}: {dt*1000:.1f} ms  {status}")
print(f"  RSS during {rss()}")
stop = True
for s in socks: s.close()
time.sleep(1)
print(f"  RSS after close {rss()}")
