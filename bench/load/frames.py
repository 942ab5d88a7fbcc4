#!/usr/bin/env python3
"""Frames of one simulation fetched cold (the goal: >= 150 frames/s for 60 cold frames, 2 clients), standard library only.

POSTs a 2 s Panda /simulate with render {fps 30, 640 x 480} (60 frames, none drawn yet), then
`clients` threads, each on its own keep-alive connection, fetch every frame once between them
(a shared counter hands out k = 0, 1, 2, ...; mode "split") or each fetches all 60 (mode "each":
two viewers of one simulation). Prints the wall clock from the first request to the last answer,
frames/s delivered, the first frame's latency, and the server's CPU time per frame drawn (the sum
over its threads and its child processes' threads (the renderer processes) of
/proc/PID/task/*/schedstat, which survives a loaded machine where wall clock does not). Every answer is checked to be a PNG.
Usage: frames.py http://127.0.0.1:PORT SERVER_PID [clients=2] [mode=split|each] [rounds=3]"""
import http.client, json, os, statistics, sys, threading, time
from urllib.parse import urlparse

base = urlparse(sys.argv[1])
pid = int(sys.argv[2])
clients = int(sys.argv[3]) if len(sys.argv) > 3 else 2
mode = sys.argv[4] if len(sys.argv) > 4 else "split"
rounds = int(sys.argv[5]) if len(sys.argv) > 5 else 3


def cpu_ns(p=None):
    """CPU time of the server's threads and of its child processes' (the renderer processes)."""
    p = pid if p is None else p
    total = 0
    try: tids = os.listdir(f"/proc/{p}/task")
    except OSError: return 0
    for tid in tids:
        try:
            with open(f"/proc/{p}/task/{tid}/schedstat") as f: total += int(f.read().split()[0])
            if p == pid:
                with open(f"/proc/{p}/task/{tid}/children") as f:
                    total += sum(cpu_ns(int(c)) for c in f.read().split())
        except OSError: pass
    return total


def connect(): return http.client.HTTPConnection(base.hostname, base.port, timeout=120)


def get_json(conn, method, path, body=None):
    conn.request(method, path, body=json.dumps(body) if body is not None else None,
                 headers={"Content-Type": "application/json"})
    r = conn.getresponse(); data = r.read()
    assert r.status in (200, 201), (path, r.status, data[:300])
    return json.loads(data)


c = connect()
panda = get_json(c, "GET", "/robots/panda")
n = panda["dof"]
q0 = [(j["limits"]["lower"] + j["limits"]["upper"]) / 2 for j in panda["joints"] if j["type"] != "fixed"][:n]


def one_round():
    sim = get_json(c, "POST", "/simulate", {"robot": "panda", "q0": q0, "qd0": [0.5] * n, "dt": 0.002,
                                            "duration": 2.0, "render": {"fps": 30, "width": 640, "height": 480}})
    urls = sim["frames"]
    assert len(urls) == 60, len(urls)
    next_k = iter(range(len(urls)))
    lock = threading.Lock()
    first = []
    fetched = [0]

    def frames_to_fetch():
        if mode == "each":
            yield from range(len(urls))
            return
        while True:
            with lock: k = next(next_k, None)
            if k is None: return
            yield k

    def client():
        conn = connect()
        for k in frames_to_fetch():
            t0 = time.perf_counter()
            conn.request("GET", urls[k]); r = conn.getresponse(); png = r.read()
            assert r.status == 200 and png[:8] == b"\x89PNG\r\n\x1a\n", (urls[k], r.status)
            with lock:
                fetched[0] += 1
                if k == 0: first.append(time.perf_counter() - t0)

    c0 = cpu_ns(); t0 = time.perf_counter()
    threads = [threading.Thread(target=client) for _ in range(clients)]
    for t in threads: t.start()
    for t in threads: t.join()
    wall = time.perf_counter() - t0
    cpu_ms = (cpu_ns() - c0) / 1e6
    return wall, fetched[0], min(first), cpu_ms / len(urls)


print(f"clients {clients}, mode {mode}, load average at start {os.getloadavg()[0]:.1f}")
print("| round | wall | frames served | frames/s | first frame | server CPU per frame drawn |")
print("|---|---|---|---|---|---|")
rows = []
for i in range(rounds):
    wall, served, first, cpu = one_round()
    rows.append((served / wall, first, cpu))
    print(f"| {i} | {wall*1e3:.0f} ms | {served} | {served/wall:.0f} | {first*1e3:.0f} ms | {cpu:.1f} ms |", flush=True)
print(f"median: {statistics.median(r[0] for r in rows):.0f} frames/s, first frame "
      f"{statistics.median(r[1] for r in rows)*1e3:.0f} ms, server CPU {statistics.median(r[2] for r in rows):.1f} ms/frame")
