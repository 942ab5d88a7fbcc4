#!/usr/bin/env python3
"""Where the time of a 10,000-state Panda /inverse-dynamics batch goes, end to end on loopback
(standard library only). Each stage is the difference of two requests that share everything
but that stage:
  parse    the body with an unknown robot (404 after the whole document is decoded)
  full     the real batch (read the fields, compute, write, send), answer as JSON or CBOR
Usage: batch_stages.py http://127.0.0.1:PORT [runs]"""
import http.client, json, random, statistics, sys, time
from urllib.parse import urlparse

from cbor_min import cbor

base = urlparse(sys.argv[1])
runs = int(sys.argv[2]) if len(sys.argv) > 2 else 15
conn = http.client.HTTPConnection(base.hostname, base.port)
conn.request("GET", "/robots/panda")
n = json.loads(conn.getresponse().read())["dof"]
random.seed(1)


def vec(): return [random.uniform(-1, 1) for _ in range(n)]
states = [{"q": vec(), "qd": vec(), "qdd": vec()} for _ in range(10000)]
bodies = {}
for robot in ("panda", "no-such-robot"):
    body = {"robot": robot, "states": states}
    bodies[("json", robot)] = json.dumps(body).encode()
    bodies[("cbor", robot)] = cbor(body)
media = {"json": "application/json", "cbor": "application/cbor"}


def median_ms(path, data, fmt_in, fmt_out, status):
    global conn
    conn.close()  # a fresh keep-alive connection: building the bodies outlasts the server's idle timeout
    conn = http.client.HTTPConnection(base.hostname, base.port)
    t = []
    for _ in range(runs):
        t0 = time.perf_counter()
        conn.request("POST", path, body=data, headers={"Content-Type": media[fmt_in], "Accept": media[fmt_out]})
        r = conn.getresponse(); payload = r.read()
        t.append((time.perf_counter() - t0) * 1e3)
        assert r.status == status, (path, r.status, payload[:300])
    return statistics.median(t), len(payload)


for fmt in ("json", "cbor"):
    body, bad = bodies[(fmt, "panda")], bodies[(fmt, "no-such-robot")]
    parse, _ = median_ms("/inverse-dynamics", bad, fmt, fmt, 404)
    rows = [(f"{fmt} body ({len(body) / 1e6:.2f} MB), unknown robot: receive + parse (404 after decoding)", parse)]
    for out in ("json", "cbor"):
        full, size = median_ms("/inverse-dynamics", body, fmt, out, 200)
        rows.append((f"  full batch, {fmt} in / {out} out ({size / 1e6:.2f} MB answer)", full))
    for name, ms in rows:
        print(f"| {name} | {ms:.1f} ms |")
print(f"(medians of {runs} runs each, client time, one keep-alive connection)")
