#!/usr/bin/env python3
"""The server's CPU time per request for the 10,000-state Panda /inverse-dynamics batch and the
10 s RK4 /simulate, by stage (standard library only). CPU time survives a loaded machine where
wall-clock time does not: it is the sum over the server's threads of the time they ran
(/proc/PID/task/*/schedstat, ns), read before and after `runs` identical requests; wall-clock
medians (client side) are printed beside it.
Stages (each a request that shares everything with the next but one stage):
  receive  the body behind one invalid first byte: decoding stops at byte 0 (400)
  parse    the body with an unknown robot: 404 after the whole document is decoded
  full     the real batch (read the fields, compute, write, send), answer as JSON or CBOR
  stored   (--only=stored --data=DIR, the server's --data): GET of a stored max-size result
           (a 4,000,000 steps x dof UR5 run), streamed from its stored answer with and without
           gzip, then with the stored answer moved aside, so the same GET decodes the result and
           writes the answer again (the path every GET took before answers were stored); the
           server's RSS after each series. The server needs --max-response-bytes above ~400 MB.
Usage: cpu_per_request.py http://127.0.0.1:PORT SERVER_PID [runs] [--only=json,cbor,typed,gzip,simulate]"""
import gzip, http.client, json, os, random, statistics, sys, time
from urllib.parse import urlparse

from cbor_min import Typed, cbor

base = urlparse(sys.argv[1])
pid = int(sys.argv[2])
runs = int(sys.argv[3]) if len(sys.argv) > 3 and not sys.argv[3].startswith("--") else 10
only = next((a.split("=", 1)[1].split(",") for a in sys.argv if a.startswith("--only=")),
            ["json", "cbor", "typed", "gzip", "simulate"])
data_dir = next((a.split("=", 1)[1] for a in sys.argv if a.startswith("--data=")), None)
conn = http.client.HTTPConnection(base.hostname, base.port)
conn.request("GET", "/robots/panda")
panda = json.loads(conn.getresponse().read())
n = panda["dof"]
# The simulation starts at rest in the middle of every joint's range (limits are enforced).
q0 = [(j["limits"]["lower"] + j["limits"]["upper"]) / 2 if "lower" in j.get("limits", {}) else 0.0
      for j in panda["joints"] if j["type"] != "fixed"][:n]
random.seed(1)


def vec(): return [random.uniform(-1, 1) for _ in range(n)]
states = [{"q": vec(), "qd": vec(), "qdd": vec()} for _ in range(10000)]
typed_states = [{k: Typed(v) for k, v in s.items()} for s in states]
media = {"json": "application/json", "cbor": "application/cbor"}


def cpu_ns():
    total = 0
    for tid in os.listdir(f"/proc/{pid}/task"):
        try:
            with open(f"/proc/{pid}/task/{tid}/schedstat") as f: total += int(f.read().split()[0])
        except OSError: pass  # a thread that ended between listdir and open
    return total


def measure(label, path, data, fmt_in, fmt_out, status, extra=None):
    global conn
    conn.close()  # a fresh keep-alive connection: building the bodies outlasts the idle timeout
    conn = http.client.HTTPConnection(base.hostname, base.port)
    headers = {"Content-Type": media[fmt_in], "Accept": media[fmt_out], **(extra or {})}
    def once():
        conn.request("POST", path, body=data, headers=headers)
        r = conn.getresponse(); payload = r.read()
        assert r.status == status, (label, r.status, payload[:300])
        return payload
    payload = once()  # warm-up: thread-local workspaces, the allocator's arenas
    wall = []
    c0 = cpu_ns()
    for _ in range(runs):
        t0 = time.perf_counter(); once(); wall.append((time.perf_counter() - t0) * 1e3)
    cpu = (cpu_ns() - c0) / runs / 1e6
    print(f"| {label} | {len(data)/1e6:.2f} MB | {len(payload)/1e6:.2f} MB | {cpu:.1f} ms | {statistics.median(wall):.1f} ms |",
          flush=True)


print(f"runs per row: {runs}; load average at start: {os.getloadavg()[0]:.1f}")
print("| request | body | answer | server CPU / request | wall median |")
print("|---|---|---|---|---|")
for fmt in ("json", "cbor", "typed"):
    if fmt not in only: continue
    wire = "cbor" if fmt == "typed" else fmt
    enc = (lambda b: json.dumps(b).encode()) if fmt == "json" else cbor
    st = typed_states if fmt == "typed" else states
    body, bad = enc({"robot": "panda", "states": st}), enc({"robot": "no-such-robot", "states": st})
    name = {"json": "JSON", "cbor": "CBOR", "typed": "CBOR typed arrays"}[fmt]
    measure(f"{name}: receive (400 at byte 0)", "/inverse-dynamics", b"\xff" + body[1:], wire, wire, 400)
    measure(f"{name}: receive + parse (404)", "/inverse-dynamics", bad, wire, wire, 404)
    measure(f"{name} in, JSON out", "/inverse-dynamics", body, wire, "json", 200)
    measure(f"{name} in, CBOR out", "/inverse-dynamics", body, wire, "cbor", 200)
if "gzip" in only:
    body = json.dumps({"robot": "panda", "states": states}).encode()
    measure("JSON gzip in, JSON out", "/inverse-dynamics", gzip.compress(body, 6), "json", "json", 200,
            {"Content-Encoding": "gzip"})
if "simulate" in only:
    sim = json.dumps({"robot": "panda", "q0": q0, "qd0": [0.0] * n, "dt": 0.001, "duration": 10.0,
                      "integrator": "rk4"}).encode()
    measure("/simulate 10 s RK4, JSON out", "/simulate", sim, "json", "json", 200)
    measure("/simulate 10 s RK4, CBOR out", "/simulate", sim, "json", "cbor", 200)


def rss_mb():
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"): return int(line.split()[1]) / 1024
    return 0.0


def get_series(label, path, coding):
    c = http.client.HTTPConnection(base.hostname, base.port, timeout=600)
    wall, first, size = [], [], 0
    c0 = cpu_ns()
    for _ in range(runs):
        t0 = time.perf_counter()
        c.request("GET", path, headers={"Accept-Encoding": coding})
        r = c.getresponse()
        chunk = r.read(1)
        first.append((time.perf_counter() - t0) * 1e3)
        size = len(chunk) + len(r.read())
        assert r.status == 200, (label, r.status)
        wall.append((time.perf_counter() - t0) * 1e3)
    cpu = (cpu_ns() - c0) / runs / 1e6
    c.close()
    print(f"| {label} | {size/1e6:.1f} MB | {cpu:.0f} ms | {statistics.median(first):.0f} ms | "
          f"{statistics.median(wall):.0f} ms | {rss_mb():.0f} MB |", flush=True)


if "stored" in only:
    c = http.client.HTTPConnection(base.hostname, base.port, timeout=600)
    c.request("GET", "/robots/ur5"); dof = json.loads(c.getresponse().read())["dof"]
    steps = 4000000 // dof
    sim = json.dumps({"robot": "ur5", "q0": [0.0] * dof, "dt": 0.0001, "steps": steps, "integrator": "euler",
                      "joint_limits": "ignore", "async": True}).encode()
    c.request("POST", "/simulate", body=sim, headers={"Content-Type": "application/json"})
    r = c.getresponse(); job = json.loads(r.read()); assert r.status == 202, job
    path = job["url"]
    while True:
        c.request("GET", path, headers={"Accept-Encoding": "gzip"}); r = c.getresponse(); body = r.read()
        if r.getheader("Vary") == "Accept-Encoding": break  # the stored answer (a job's state has none)
        doc = json.loads(gzip.decompress(body) if r.getheader("Content-Encoding") == "gzip" else body)
        assert doc.get("status") in ("queued", "running"), doc
        time.sleep(1)
    print(f"\n{steps} steps x {dof} joints stored; runs per row: {runs}; RSS before: {rss_mb():.0f} MB")
    print("| GET /simulations/{id} | sent | server CPU / GET | first byte (median) | whole (median) | RSS after |")
    print("|---|---|---|---|---|---|")
    get_series("stored answer, gzip", path, "gzip")
    get_series("stored answer, inflated", path, "identity")
    if data_dir:
        answer = os.path.join(data_dir, "simulations", path.rsplit("/", 1)[1], "answer.json.gz")
        os.rename(answer, answer + ".aside")
        get_series("decoded + written again, identity", path, "identity")
        get_series("decoded + written again, gzip (httplib)", path, "gzip")
        os.rename(answer + ".aside", answer)
