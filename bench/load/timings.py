#!/usr/bin/env python3
"""Times big requests against a running chaindyn-server (standard library only; CBOR encoded
by hand: a map of arrays of float64 is all we need)."""
import http.client, json, random, statistics, sys, time
from urllib.parse import urlparse

from cbor_min import cbor

base = urlparse(sys.argv[1])
conn = http.client.HTTPConnection(base.hostname, base.port)
robot = "panda"
conn.request("GET", f"/robots/{robot}")
n = json.loads(conn.getresponse().read())["dof"]
random.seed(1)

def vec(): return [random.uniform(-1, 1) for _ in range(n)]
states = [{"q": vec(), "qd": vec(), "qdd": vec()} for _ in range(10000)]
body = {"robot": robot, "states": states}
as_json = json.dumps(body).encode()
as_cbor = cbor(body)

def timed(path, data, ctype, accept, runs):
    out = []
    for _ in range(runs):
        t0 = time.perf_counter()
        conn.request("POST", path, body=data, headers={"Content-Type": ctype, "Accept": accept})
        r = conn.getresponse(); payload = r.read()
        out.append((time.perf_counter() - t0) * 1e3)
        assert r.status == 200, (r.status, payload[:300])
    out.sort()
    return out, len(payload)

for name, data, ctype in (("JSON", as_json, "application/json"), ("CBOR", as_cbor, "application/cbor")):
    t, size = timed("/inverse-dynamics", data, ctype, ctype, 20)
    print(f"10,000-state batch /inverse-dynamics {name}: request {len(data)/1e6:.2f} MB, answer {size/1e6:.2f} MB, "
          f"median {statistics.median(t):.1f} ms, p90 {t[int(0.9*len(t))-1]:.1f} ms, min {t[0]:.1f} ms (20 runs, client time)")

# The book's equations alone (joint_limits "ignore"), as Simulate1000RK4 benchmarks them; q0 = 0 is
# outside some Panda joint ranges, which "enforce" (the default) refuses.
sim = json.dumps({"robot": robot, "q0": [0.0] * n, "qd0": [0.0] * n, "dt": 0.001, "duration": 10.0,
                  "integrator": "rk4", "joint_limits": "ignore"}).encode()
t, size = timed("/simulate", sim, "application/json", "application/json", 10)
print(f"POST /simulate 10 s at 1 kHz RK4 ({n} joints, 10,000 steps): answer {size/1e6:.2f} MB JSON, "
      f"median {statistics.median(t):.1f} ms, min {t[0]:.1f} ms (10 runs, client time, result stored with fsync)")
