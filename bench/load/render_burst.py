#!/usr/bin/env python3
"""Memory after a burst of heavy pictures: N concurrent POST /render of a robot with V visuals of
one T-triangle mesh, then the RSS of the server and its renderer processes at intervals after
they finish.

  bench/load/render_burst.py HOST PORT PID [N=4] [VISUALS=256] [TRIANGLES=100000]

The mesh (a binary STL: a sphere-like grid of T triangles) and the URDF (one link, VISUALS
<visual>s of it) are generated here and uploaded as robot "burst". The server must allow the
picture (--max-triangles >= VISUALS x TRIANGLES, or 0) and the time (--compute-timeout).
Prints per-render status and seconds, and VmRSS before, right after, and 2 s / 10 s after.
"""
import http.client, math, os, struct, sys, threading, time, uuid

host, port, pid = sys.argv[1], int(sys.argv[2]), sys.argv[3]
n = int(sys.argv[4]) if len(sys.argv) > 4 else 4
visuals = int(sys.argv[5]) if len(sys.argv) > 5 else 256
triangles = int(sys.argv[6]) if len(sys.argv) > 6 else 100000


def rss_mib(p=None):
    """VmRSS of the server and of its child processes (the renderer processes)."""
    p = pid if p is None else p
    total = 0.0
    try:
        for line in open(f"/proc/{p}/status"):
            if line.startswith("VmRSS"):
                total += int(line.split()[1]) / 1024
        if p == pid:
            for tid in os.listdir(f"/proc/{p}/task"):
                with open(f"/proc/{p}/task/{tid}/children") as f:
                    total += sum(rss_mib(c) for c in f.read().split())
    except OSError:
        pass
    return total


def sphere_stl(t):
    """Binary STL of a UV sphere (radius 0.05 m) with about t triangles (2 per grid cell)."""
    rings = max(2, int(math.sqrt(t / 4)))
    segs = max(3, t // (2 * rings))
    def p(r, s):
        th, ph = math.pi * r / rings, 2 * math.pi * s / segs
        return (0.05 * math.sin(th) * math.cos(ph), 0.05 * math.sin(th) * math.sin(ph), 0.05 * math.cos(th))
    tris = []
    for r in range(rings):
        for s in range(segs):
            a, b, c, d = p(r, s), p(r + 1, s), p(r + 1, s + 1), p(r, s + 1)
            tris.append((a, b, c))
            tris.append((a, c, d))
    out = bytearray(80) + struct.pack("<I", len(tris))
    for tri in tris:
        out += struct.pack("<12fH", 0, 0, 0, *tri[0], *tri[1], *tri[2], 0)
    return bytes(out), len(tris)


def urdf(v):
    vis = "".join(
        f'<visual><origin xyz="{0.02 * (i % 16)} {0.02 * (i // 16)} 0"/>'
        f'<geometry><mesh filename="meshes/ball.stl"/></geometry></visual>' for i in range(v))
    return (f'<robot name="burst"><link name="base"/><link name="arm"><inertial><mass value="1"/>'
            f'<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>{vis}</link>'
            f'<joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>'
            f'<limit lower="-3" upper="3" effort="1" velocity="1"/></joint></robot>')


def upload(stl):
    boundary = uuid.uuid4().hex
    body = (f"--{boundary}\r\nContent-Disposition: form-data; name=\"urdf\"\r\n\r\n{urdf(visuals)}\r\n"
            f"--{boundary}\r\nContent-Disposition: form-data; name=\"mesh\"; filename=\"meshes/ball.stl\"\r\n"
            f"Content-Type: application/octet-stream\r\n\r\n").encode() + stl + f"\r\n--{boundary}--\r\n".encode()
    c = http.client.HTTPConnection(host, port, timeout=600)
    c.request("DELETE", "/robots/burst")
    c.getresponse().read()
    c.request("POST", "/robots?name=burst", body, {"Content-Type": f"multipart/form-data; boundary={boundary}"})
    r = c.getresponse()
    text = r.read()
    if r.status != 201:
        sys.exit(f"upload: {r.status} {text[:300]!r}")


def render(results, i):
    t = time.monotonic()
    c = http.client.HTTPConnection(host, port, timeout=900)
    c.request("POST", "/render", '{"robot":"burst","q":[0.3]}', {"Content-Type": "application/json"})
    r = c.getresponse()
    body = r.read()
    results[i] = (r.status, time.monotonic() - t, body[:160] if r.status != 200 else b"")


stl, count = sphere_stl(triangles)
upload(stl)
print(f"{n} x /render of {visuals} visuals x {count} triangles = {visuals * count} per picture")
print(f"  RSS before {rss_mib():.0f} MiB")
results = [None] * n
threads = [threading.Thread(target=render, args=(results, i)) for i in range(n)]
for th in threads: th.start()
peak = 0
while any(th.is_alive() for th in threads):
    peak = max(peak, rss_mib())
    time.sleep(0.2)
for i, (status, secs, detail) in enumerate(results):
    print(f"  render {i}: {status} in {secs:.1f} s {detail.decode(errors='replace')}")
print(f"  RSS peak {peak:.0f} MiB, right after {rss_mib():.0f} MiB")
for wait in (2, 10):
    time.sleep(wait - (2 if wait == 10 else 0))
    print(f"  RSS {wait} s after {rss_mib():.0f} MiB")
