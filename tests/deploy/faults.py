#!/usr/bin/env python3
"""Fault-injection proofs (crashes, a full disk, vanishing clients), driven by tests/deploy/faults.sh (see docs/faults.md).

  faults.py --server BIN --work DIR [--tmpfs DIR] [--nginx BIN] [--cases 1,2,3,4]

Cases (each prints PASS/FAIL/SKIP lines; the exit code is 1 if any case failed):
  1. kill -9 of the server during concurrent uploads (multipart, MB-sized STL meshes) and
     long simulations, several rounds, restart on the same data dir: every acknowledged write
     is there with the same bytes, nothing listed is half-written, temp leftovers harmless,
     stale temps (older than an hour) swept at start-up, fresh ones kept.
  2. disk full (data dir on a small tmpfs): 507 problem documents for uploads and
     simulations, earlier entries intact, no temp leftovers, writes work after freeing space.
  3. clients that disconnect mid-response (and clients that stop reading) while others
     query: the others all get 200, the server stays up, no 5xx, no crash in the log.
  4. slow and oversized requests: a stalled header is cut off by --header-timeout; slowloris
     clients below --threads do not block others; above --threads (16) another address is
     still answered within 1 s (one address keeps a quarter of the workers) and slow bodies
     are cut by --body-timeout; nginx in front cuts them off and serves others.
"""
import argparse
import hashlib
import http.client
import json
import os
import random
import re
import select
import shutil
import signal
import socket
import struct
import subprocess
import sys
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
ROBOTS = os.path.join(ROOT, "robots")
# A request cut by the server's death: connection refused/reset, or an answer cut short.
CUT = (OSError, http.client.HTTPException)


def log(msg):
    print(msg, flush=True)


class CaseFailed(Exception):
    pass


def check(cond, msg):
    if not cond:
        raise CaseFailed(msg)


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    p = s.getsockname()[1]
    s.close()
    return p


# ------------------------------------------------------------------------------ server ----
ALL_SERVERS = []  # every server started, stopped by main() whatever happens


class Server:
    def __init__(self, binary, work, name, data, threads=16, extra=()):
        ALL_SERVERS.append(self)
        self.binary, self.work, self.name, self.data = binary, work, name, data
        self.threads, self.extra = threads, list(extra)
        self.proc = None
        self.port = None
        self.logpath = os.path.join(work, name + ".log")
        self.starts = 0

    def start(self):
        self.port = free_port()
        self.starts += 1
        logf = open(self.logpath, "a")
        logf.write("=== start %d\n" % self.starts)
        logf.flush()
        cmd = [self.binary, "--host", "127.0.0.1", "--port", str(self.port), "--robots", ROBOTS,
               "--package-path", ROBOTS, "--data", self.data, "--threads", str(self.threads)] + self.extra
        self.proc = subprocess.Popen(cmd, stdout=logf, stderr=subprocess.STDOUT)
        logf.close()
        deadline = time.time() + 30
        while time.time() < deadline:
            if self.proc.poll() is not None:
                raise CaseFailed("%s exited with %s at start (log %s)" % (self.name, self.proc.returncode, self.logpath))
            try:
                if request(self.port, "GET", "/healthz", timeout=2)[0] == 200:
                    return self
            except OSError:
                pass
            time.sleep(0.05)
        raise CaseFailed("%s did not answer /healthz within 30 s" % self.name)

    def alive(self):
        return self.proc is not None and self.proc.poll() is None

    def kill9(self):
        if self.alive():
            self.proc.send_signal(signal.SIGKILL)
            self.proc.wait()

    def stop(self):
        if self.alive():
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()

    def log_text(self):
        with open(self.logpath, errors="replace") as f:
            return f.read()


def request(port, method, path, body=None, headers=None, timeout=60, host="127.0.0.1", source=None):
    """One request on a fresh connection (from the address `source`, default the kernel's
    choice): (status, headers dict (lower-case), body bytes)."""
    c = http.client.HTTPConnection(host, port, timeout=timeout, source_address=(source, 0) if source else None)
    try:
        h = {"Connection": "close"}
        h.update(headers or {})
        if isinstance(body, (dict, list)):
            body = json.dumps(body).encode()
            h.setdefault("Content-Type", "application/json")
        c.request(method, path, body=body, headers=h)
        r = c.getresponse()
        data = r.read()
        return r.status, {k.lower(): v for k, v in r.getheaders()}, data
    finally:
        c.close()


def problem(status, headers, body, expect_status, expect_type=None):
    """Checks a problem document (RFC 9457) with the expected status (and type suffix)."""
    check(status == expect_status, "expected %d, got %d: %s" % (expect_status, status, body[:300]))
    check(headers.get("content-type", "").startswith("application/problem+json"),
          "%d without a problem document (content-type %s)" % (status, headers.get("content-type")))
    doc = json.loads(body)
    check(doc.get("status") == expect_status, "problem status %s" % doc.get("status"))
    if expect_type:
        check(str(doc.get("type", "")).endswith(expect_type), "problem type %s, expected ...%s" % (doc.get("type"), expect_type))
    return doc


# ------------------------------------------------------------------------------ payloads ----
def make_stl(triangles):
    """A valid binary STL (finite coordinates) of `triangles` small triangles."""
    rnd = random.Random(7)
    parts = [b"\0" * 80, struct.pack("<I", triangles)]
    tri = struct.Struct("<12fH")
    for _ in range(triangles):
        x, y, z = rnd.uniform(-0.1, 0.1), rnd.uniform(-0.1, 0.1), rnd.uniform(0, 0.3)
        parts.append(tri.pack(0, 0, 1, x, y, z, x + 0.01, y, z, x, y + 0.01, z, 0))
    return b"".join(parts)


def stamped_stl(base, token):
    """`base` with a unique 80-byte header: every upload's bytes differ (sha256 per upload)."""
    head = ("chaindyn-faults " + token).encode()[:80].ljust(80, b" ")
    return head + base[80:]


def arm_urdf(name, mass, mesh=True):
    """One continuous joint about z, point-ish mass at r = 0.1 m: tau = (0.01 + m r^2) qdd."""
    vis = '<visual><geometry><mesh filename="meshes/big.stl"/></geometry></visual>' if mesh else ""
    return ('<?xml version="1.0"?><robot name="%s"><link name="base"/><link name="l1"><inertial>'
            '<origin xyz="0.1 0 0"/><mass value="%r"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/>'
            '</inertial>%s</link><joint name="j" type="continuous"><parent link="base"/><child link="l1"/>'
            '<axis xyz="0 0 1"/></joint></robot>' % (name, mass, vis))


def expected_tau(mass):
    return 0.01 + mass * 0.1 * 0.1


def multipart(fields):
    """fields: [(name, filename, content_type, bytes)] -> (body, content-type)."""
    boundary = "chaindynfaults" + os.urandom(8).hex()
    out = []
    for name, filename, ctype, data in fields:
        out.append(("--%s\r\nContent-Disposition: form-data; name=\"%s\"; filename=\"%s\"\r\n"
                    "Content-Type: %s\r\n\r\n" % (boundary, name, filename, ctype)).encode())
        out.append(data)
        out.append(b"\r\n")
    out.append(("--%s--\r\n" % boundary).encode())
    return b"".join(out), "multipart/form-data; boundary=" + boundary


def upload(port, name, urdf, stl=None, timeout=60):
    fields = [("urdf", "robot.urdf", "application/xml", urdf.encode())]
    if stl is not None:
        fields.append(("mesh", "meshes/big.stl", "model/stl", stl))
    body, ctype = multipart(fields)
    return request(port, "POST", "/robots?name=" + name, body=body, headers={"Content-Type": ctype}, timeout=timeout)


PANDA_Q0 = [0, -0.5, 0, -2, 0, 1.6, 0.8, 0.02, 0.02]
PANDA_GOAL = [0.8, 0.3, 0, -1.5, 0, 1.9, 0.8, 0.03, 0.03]


def sim_request(rnd, steps):
    goal = [g + rnd.uniform(-0.2, 0.2) for g in PANDA_GOAL]
    return {"robot": "panda", "q0": PANDA_Q0, "qd0": [0] * 9, "dt": 0.001, "steps": steps, "integrator": "rk4",
            "torques": {"controller": {"kind": "computed_torque", "goal": goal, "duration": steps * 0.001 * 0.8}}}


def trajectory_digest(doc):
    """sha256 over the stored trajectory (t, q, qd, qdd, tau, energy): identical numbers, same digest."""
    keep = {k: doc[k] for k in ("t", "q", "qd", "qdd", "tau", "energy")}
    return hashlib.sha256(json.dumps(keep, sort_keys=True).encode()).hexdigest()


def sha(b):
    return hashlib.sha256(b).hexdigest()


def temps(data):
    out = []
    for sub in ("robots", "simulations"):
        d = os.path.join(data, sub)
        if os.path.isdir(d):
            out += [os.path.join(sub, n) for n in os.listdir(d) if n.startswith(".tmp-") or n.startswith(".trash-")]
    return sorted(out)


def crash_lines(text):
    pat = re.compile(r"terminate called|Segmentation|Aborted|Sanitizer|runtime error:|core dumped|std::bad_alloc|what\(\)")
    return [l for l in text.splitlines() if pat.search(l)]


def status_counts(text):
    """HTTP statuses in the access log lines (`ts addr METHOD path STATUS bytes ms`)."""
    counts = {}
    for l in text.splitlines():
        m = re.match(r"^\S+Z \S+ [A-Z]+ \S+ (\d{3}) ", l)
        if m:
            counts[m.group(1)] = counts.get(m.group(1), 0) + 1
    return counts


# ------------------------------------------------------------------------------ case 1 ----
# argv: pid folder need_mesh(0/1) seconds [names to ignore...]; prints the temp it killed at.
WATCHER = r"""
import os, signal, sys, time
pid, d, need_mesh, limit, skip = int(sys.argv[1]), sys.argv[2], sys.argv[3] == "1", float(sys.argv[4]), set(sys.argv[5:])
t0 = time.time()
while time.time() - t0 < limit:
    for n in os.listdir(d):
        if n.startswith(".tmp-") and n not in skip and (not need_mesh or os.path.exists(os.path.join(d, n, "meshes", "big.stl"))):
            os.kill(pid, signal.SIGKILL)
            print(n)
            sys.exit(0)
    time.sleep(0.0002)
"""

def case_kill(args):
    data = os.path.join(args.work, "kill-data")
    os.makedirs(data)
    srv = Server(args.server, args.work, "kill", data, threads=16)
    base_stl = make_stl(40000)  # 2.0 MB per mesh
    sent = {}       # robot name -> (urdf, mesh sha256, mass): every upload ever attempted
    acked = {}      # robot name -> same, for the 201s
    sims = {}       # simulation id -> trajectory digest, for the 200s
    rounds, t0 = args.rounds, time.time()
    inflight_at_kill = 0
    leftovers_seen = []
    leftovers_seen_names = set()
    kills_in_write = []
    rnd = random.Random(args.seed)
    timing = random.Random(args.seed + 1)  # the kill moments: not shared with the worker threads
    for rnd_i in range(1, rounds + 1):
        srv.start()
        port = srv.port
        dead = threading.Event()
        lock = threading.Lock()
        inflight = [0]

        def uploader(w):
            k = 0
            while not dead.is_set():
                k += 1
                name = "kill%d_%d_%d" % (rnd_i, w, k)
                mass = round(rnd.uniform(1, 5), 6)
                urdf = arm_urdf(name, mass)
                stl = stamped_stl(base_stl, name + os.urandom(8).hex())
                with lock:
                    sent[name] = (urdf, sha(stl), mass)
                    inflight[0] += 1
                try:
                    st, _, body = upload(port, name, urdf, stl, timeout=30)
                except CUT:
                    dead.set()
                    return
                finally:
                    with lock:
                        inflight[0] -= 1
                if st != 201:
                    raise CaseFailed("upload %s answered %d: %s" % (name, st, body[:300]))
                with lock:
                    acked[name] = sent[name]

        def simulator(w):
            r = random.Random(rnd.random())
            while not dead.is_set():
                with lock:
                    inflight[0] += 1
                try:
                    st, _, body = request(port, "POST", "/simulate", sim_request(r, args.sim_steps), timeout=60)
                except CUT:
                    dead.set()
                    return
                finally:
                    with lock:
                        inflight[0] -= 1
                if st != 200:
                    raise CaseFailed("simulate answered %d: %s" % (st, body[:300]))
                doc = json.loads(body)
                with lock:
                    sims[doc["id"]] = trajectory_digest(doc)

        errors = []

        def guarded(fn, w):
            try:
                fn(w)
            except Exception as e:  # noqa: BLE001 (reported as the case's failure)
                errors.append(str(e))
                dead.set()

        threads = [threading.Thread(target=guarded, args=(uploader, w)) for w in range(3)]
        threads += [threading.Thread(target=guarded, args=(simulator, w)) for w in range(2)]
        for t in threads:
            t.start()
        # Round 1: a random moment. Rounds 2 and 4: the moment a simulation's temp folder exists
        # (between its first write and its rename). Round 3: the moment an upload's temp folder
        # holds a partly written mesh.
        when = ["random", "simulation write", "upload write", "simulation write"][(rnd_i - 1) % 4]
        delay = timing.uniform(0.5, 3.0)
        t_start = time.time()
        hit = ""
        if when != "random":
            # A separate process (not slowed by this one's GIL) polls for the temp and kills the
            # server the moment it sees one; the temp still being there once the server is dead
            # proves the kill landed between the first write and the rename.
            sub = "simulations" if when == "simulation write" else "robots"
            time.sleep(1.0)  # let some writes be acknowledged first
            w = subprocess.run([sys.executable, "-c", WATCHER, str(srv.proc.pid), os.path.join(data, sub),
                                "1" if sub == "robots" else "0", "20"] + sorted(leftovers_seen_names),
                               capture_output=True, text=True)
            hit = w.stdout.strip()
        else:
            time.sleep(delay)
        delay = time.time() - t_start
        with lock:  # (after a watcher's kill the clients may already have seen it: a lower bound)
            inflight_at_kill += inflight[0]
            n_in = inflight[0]
        srv.kill9()
        if hit:
            if os.path.exists(os.path.join(data, sub, hit)):
                hit = os.path.join(sub, hit)
                kills_in_write.append(when)
            else:
                hit = "missed: %s was renamed before the kill took effect" % hit
        elif when != "random":
            hit = "missed: no %s temp seen in 20 s, killed then" % when
        dead.set()
        for t in threads:
            t.join()
        check(not errors, "; ".join(errors))
        left = [x for x in temps(data) if os.path.basename(x) not in leftovers_seen_names]
        leftovers_seen += left
        leftovers_seen_names.update(os.path.basename(x) for x in left)
        log("  round %d: kill -9 at %s after %.2f s%s with %d requests in flight; acknowledged so far: %d uploads, "
            "%d simulations; new temp leftovers on disk: %s" % (rnd_i, "a random moment" if when == "random" else
                                                            ("the moment of an " if when[0] == "u" else "the moment of a ") + when, delay,
                                                            " (%s)" % hit if hit else "", n_in, len(acked),
                                                            len(sims), left or "none"))

    # Plant stale and fresh temps: start-up sweeps temps older than an hour (another replica
    # may be writing a fresh one), and neither kind is ever listed.
    old = time.time() - 2 * 3600
    planted_old = [os.path.join(data, "robots", ".tmp-0123456789abcdef-stale"),
                   os.path.join(data, "simulations", ".tmp-" + "ab" * 16)]
    planted_fresh = os.path.join(data, "robots", ".tmp-fedcba9876543210-fresh")
    for p in planted_old + [planted_fresh]:
        os.makedirs(os.path.join(p, "meshes"), exist_ok=True)
        with open(os.path.join(p, "robot.urdf"), "w") as f:
            f.write("<robot name=\"half")  # half-written on purpose
        with open(os.path.join(p, "meshes", "big.stl"), "wb") as f:
            f.write(base_stl[:1000])
    for p in planted_old:
        for dp, dn, fn in os.walk(p):
            for n in dn + fn:
                os.utime(os.path.join(dp, n), (old, old))
        os.utime(p, (old, old))

    srv.start()
    port = srv.port
    check(rounds < 3 or ("simulation write" in kills_in_write and "upload write" in kills_in_write),
          "no kill landed in the middle of both a simulation write and an upload write: %s" % kills_in_write)
    check(len(acked) >= 3 and len(sims) >= 2,
          "too few acknowledged writes to prove anything (%d uploads, %d simulations)" % (len(acked), len(sims)))
    # Every acknowledged upload is listed, loads, answers a query with its own mass, and its
    # files on disk are the bytes that were sent.
    st, _, body = request(port, "GET", "/robots")
    check(st == 200, "GET /robots answered %d" % st)
    listed = {r["name"] for r in json.loads(body)["robots"] if r["source"] == "uploaded"}
    missing = sorted(set(acked) - listed)
    check(not missing, "acknowledged uploads not listed after restart: %s" % missing[:5])
    check(not (listed - set(sent)), "listed robots nobody uploaded: %s" % sorted(listed - set(sent))[:5])
    for name in sorted(listed):
        urdf, mesh_sha, mass = sent[name]
        st, _, body = request(port, "GET", "/robots/" + name)
        check(st == 200, "listed robot %s: GET answered %d %s" % (name, st, body[:200]))
        st, _, body = request(port, "GET", "/robots/%s/urdf" % name)
        check(st == 200 and body.decode() == urdf, "robot %s: stored URDF differs from the upload" % name)
        with open(os.path.join(data, "robots", name, "meshes", "big.stl"), "rb") as f:
            check(sha(f.read()) == mesh_sha, "robot %s: stored mesh differs from the upload (torn write)" % name)
        st, _, body = request(port, "POST", "/inverse-dynamics",
                              {"robot": name, "q": [0.3], "qd": [0.0], "qdd": [1.0], "gravity": [0, 0, -9.81]})
        check(st == 200, "robot %s: inverse-dynamics answered %d %s" % (name, st, body[:200]))
        tau = json.loads(body)["tau"][0]
        check(abs(tau - expected_tau(mass)) <= 1e-9 * expected_tau(mass),
              "robot %s: tau %r, expected %r" % (name, tau, expected_tau(mass)))
    # Every acknowledged simulation reads back with the same numbers; every stored folder loads.
    for sid, digest in sims.items():
        st, _, body = request(port, "GET", "/simulations/" + sid)
        check(st == 200, "acknowledged simulation %s: GET answered %d" % (sid, st))
        check(trajectory_digest(json.loads(body)) == digest, "simulation %s: trajectory differs after restart" % sid)
    stored = [n for n in os.listdir(os.path.join(data, "simulations")) if not n.startswith(".")]
    for sid in stored:
        st, _, body = request(port, "GET", "/simulations/" + sid)
        check(st == 200, "stored simulation folder %s does not load (%d): half-written?" % (sid, st))
    # Stale temps swept, the fresh one kept (another replica may be writing it), none listed.
    for p in planted_old:
        check(not os.path.exists(p), "stale temp %s (2 h old) not swept at start-up" % os.path.relpath(p, data))
    check(os.path.exists(planted_fresh), "a fresh temp (possibly another replica's write) was removed")
    # Writes work after the crashes, also for a name whose upload was cut by the kill.
    unacked = sorted(set(sent) - listed)
    name = unacked[0] if unacked else "kill_after"
    st, _, body = upload(port, name, arm_urdf(name, 2.0), stamped_stl(base_stl, "after"))
    check(st == 201, "upload after restart (%s) answered %d %s" % (name, st, body[:200]))
    st, _, body = request(port, "POST", "/simulate", sim_request(random.Random(1), 500))
    check(st == 200, "simulate after restart answered %d" % st)
    srv.stop()
    crashes = crash_lines(srv.log_text())
    check(not crashes, "crash lines in the log: %s" % crashes[:3])
    return ("%d rounds of kill -9 (%d in the middle of a write: %s; at least %d requests in flight at the kills), %d acknowledged uploads (2 MB meshes) + "
            "%d acknowledged simulations (%d steps, Panda) all intact after restart; %d listed uploads and %d stored "
            "simulations all load; %d temp leftovers seen, none listed; stale temps swept, fresh kept; %.1f s"
            % (rounds, len(kills_in_write), ", ".join(kills_in_write), inflight_at_kill, len(acked), len(sims), args.sim_steps, len(listed), len(stored),
               len(leftovers_seen), time.time() - t0))


# ------------------------------------------------------------------------------ case 2 ----
def case_disk_full(args):
    if not args.tmpfs:
        return None
    t0 = time.time()
    data = os.path.join(args.tmpfs, "data")
    os.makedirs(data)
    srv = Server(args.server, args.work, "full", data, threads=8).start()
    port = srv.port
    mesh_1m = make_stl(20000)
    # Entries written before the disk fills.
    st, _, body = upload(port, "before_full", arm_urdf("before_full", 1.5), stamped_stl(mesh_1m, "before"))
    check(st == 201, "first upload answered %d %s" % (st, body[:200]))
    st, _, body = upload(port, "big_to_delete", arm_urdf("big_to_delete", 2.5), stamped_stl(mesh_1m, "big"))
    check(st == 201, "second upload answered %d %s" % (st, body[:200]))
    before_sha = sha(stamped_stl(mesh_1m, "before"))
    st, _, body = request(port, "POST", "/simulate", sim_request(random.Random(2), 300))
    check(st == 200, "simulate before full answered %d" % st)
    doc = json.loads(body)
    sim_id, sim_digest = doc["id"], trajectory_digest(doc)

    def intact():
        st, _, body = request(port, "POST", "/inverse-dynamics", {"robot": "before_full", "q": [0], "qd": [0], "qdd": [1]})
        check(st == 200 and abs(json.loads(body)["tau"][0] - expected_tau(1.5)) < 1e-12, "before_full no longer answers")
        with open(os.path.join(data, "robots", "before_full", "meshes", "big.stl"), "rb") as f:
            check(sha(f.read()) == before_sha, "before_full's mesh changed")
        st, _, body = request(port, "GET", "/simulations/" + sim_id)
        check(st == 200 and trajectory_digest(json.loads(body)) == sim_digest, "simulation %s changed or lost" % sim_id)

    # Nearly full: ~300 KB free, a 1 MB mesh fails half-way through its write.
    filler = os.path.join(args.tmpfs, "filler")

    def fill(leave):
        with open(filler, "ab") as f:
            while True:
                free = shutil.disk_usage(args.tmpfs).free
                if free <= leave:
                    break
                try:
                    f.write(b"\0" * min(65536, max(4096, free - leave)))
                    f.flush()
                except OSError:
                    break
    fill(300 * 1024)
    answers = []
    st, h, body = upload(port, "mid_write", arm_urdf("mid_write", 1.0), stamped_stl(mesh_1m, "mid"))
    doc = problem(st, h, body, 507, "storage")
    answers.append("upload 1 MB with 300 KB free: %d %s" % (st, doc.get("detail", "")[:80]))
    check(temps(data) == [], "temp left behind after a failed upload: %s" % temps(data))
    check(not os.path.exists(os.path.join(data, "robots", "mid_write")), "a failed upload became visible")
    # Completely full.
    fill(0)
    st, h, body = upload(port, "when_full", arm_urdf("when_full", 1.0, mesh=False))
    problem(st, h, body, 507, "storage")
    answers.append("small upload on a full disk: %d" % st)
    st, h, body = request(port, "POST", "/simulate", sim_request(random.Random(3), 2000))
    doc = problem(st, h, body, 507, "storage")
    answers.append("simulate on a full disk: %d %s" % (st, doc.get("detail", "")[:100]))
    check(temps(data) == [], "temp left behind after a failed simulation: %s" % temps(data))
    # A frame is still drawn and served: its cache file is an optimisation, skipped when full.
    st, h, body = request(port, "GET", "/simulations/%s/frames/0.png" % sim_id)
    check(st == 200 and body[:8] == b"\x89PNG\r\n\x1a\n", "frame on a full disk answered %d" % st)
    check(not os.listdir(os.path.join(data, "simulations", sim_id, "frames")), "a frame temp or a torn frame was left")
    answers.append("frame on a full disk: 200 PNG (not cached)")
    st, _, body = request(port, "GET", "/robots")
    names = {r["name"] for r in json.loads(body)["robots"]}
    check(st == 200 and "when_full" not in names and "mid_write" not in names, "a failed upload is listed")
    check(srv.alive(), "server died on a full disk")
    intact()
    # Queries that need no disk still work.
    st, _, _ = request(port, "POST", "/inverse-dynamics", {"robot": "panda", "q": [0] * 9, "qd": [0] * 9, "qdd": [0] * 9})
    check(st == 200, "a query on a full disk answered %d" % st)
    # Free space by deleting a robot: writes work again.
    st, _, body = request(port, "DELETE", "/robots/big_to_delete")
    check(st == 204, "DELETE on a full disk answered %d %s" % (st, body[:200]))
    st, _, body = upload(port, "after_delete", arm_urdf("after_delete", 3.0, mesh=False))
    check(st == 201, "upload after freeing space answered %d %s" % (st, body[:200]))
    st, _, body = request(port, "POST", "/inverse-dynamics", {"robot": "after_delete", "q": [0], "qd": [0], "qdd": [1]})
    check(st == 200 and abs(json.loads(body)["tau"][0] - expected_tau(3.0)) < 1e-12, "after_delete does not answer")
    # Free the rest: the big writes work again.
    os.remove(filler)
    st, _, body = upload(port, "after_free", arm_urdf("after_free", 1.0), stamped_stl(mesh_1m, "after"))
    check(st == 201, "upload after removing the filler answered %d %s" % (st, body[:200]))
    st, _, body = request(port, "POST", "/simulate", sim_request(random.Random(4), 2000))
    check(st == 200, "simulate after removing the filler answered %d" % st)
    intact()
    check(temps(data) == [], "temps left: %s" % temps(data))
    # And after a restart on the same (once full) data dir.
    srv.stop()
    srv.start()
    port = srv.port
    intact()
    srv.stop()
    crashes = crash_lines(srv.log_text())
    check(not crashes, "crash lines in the log: %s" % crashes[:3])
    size = shutil.disk_usage(args.tmpfs).total
    return ("data dir on a %.1f MB tmpfs: %s; earlier entries byte-identical, no temps left, writes work again "
            "after a DELETE and after removing the filler, and after a restart; %.1f s"
            % (size / 2**20, "; ".join(answers), time.time() - t0))


# ------------------------------------------------------------------------------ case 3 ----
def case_disconnect(args):
    t0 = time.time()
    data = os.path.join(args.work, "disc-data")
    os.makedirs(data)
    srv = Server(args.server, args.work, "disconnect", data, threads=16, extra=["--write-timeout", "2"]).start()
    port = srv.port
    rnd = random.Random(args.seed)
    big_sim = json.dumps(sim_request(rnd, 12000)).encode()  # ~9 MB of JSON
    states = [{"q": [rnd.uniform(-1, 1) for _ in range(9)], "qd": [0.1] * 9, "qdd": [0.2] * 9} for _ in range(10000)]
    big_batch = json.dumps({"robot": "panda", "states": states}).encode()

    def raw(path, body):
        return (("POST %s HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: %d\r\n\r\n"
                 % (path, len(body))).encode() + body)

    stop = threading.Event()
    bad = []
    ok = [0]
    lock = threading.Lock()

    def normal():
        while not stop.is_set():
            try:
                st, _, body = request(port, "POST", "/inverse-dynamics",
                                      {"robot": "ur5", "q": [0.1] * 6, "qd": [0.2] * 6, "qdd": [0.3] * 6}, timeout=20)
                st2, _, _ = request(port, "GET", "/robots", timeout=20)
            except OSError as e:
                with lock:
                    bad.append("normal client: %s" % e)
                return
            with lock:
                if st == 200 and st2 == 200:
                    ok[0] += 2
                else:
                    bad.append("normal client got %d/%d" % (st, st2))

    cut = [0]

    def disconnector(w):
        for i in range(args.disconnects):
            s = socket.create_connection(("127.0.0.1", port), timeout=30)
            s.sendall(raw("/simulate" if (i + w) % 2 == 0 else "/inverse-dynamics", big_sim if (i + w) % 2 == 0 else big_batch))
            got = s.recv(64)
            if i % 2:  # half with a reset (SO_LINGER 0), half with an orderly close
                s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
            s.close()
            with lock:
                if got.startswith(b"HTTP/1.1 200"):
                    cut[0] += 1
                else:
                    bad.append("big request answered %r" % got[:40])

    normals = [threading.Thread(target=normal) for _ in range(3)]
    discs = [threading.Thread(target=disconnector, args=(w,)) for w in range(2)]
    for t in normals + discs:
        t.start()
    for t in discs:
        t.join()
    # Clients that stop reading (tiny receive window, never read): the write timeout (2 s here)
    # frees their threads; meanwhile the normal clients keep going.
    stalled = []
    for _ in range(4):
        s = socket.socket()
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        s.connect(("127.0.0.1", port))
        s.sendall(raw("/simulate", big_sim))
        stalled.append(s)
    # Wait until each has its answer started (the simulation computed: headers readable), then
    # longer than the write timeout, before reading anything.
    deadline = time.time() + 120
    pending = list(stalled)
    while pending and time.time() < deadline:
        r, _, _ = select.select(pending, [], [], 1)
        pending = [x for x in pending if x not in r]
    check(not pending, "%d stalled readers never got an answer started" % len(pending))
    time.sleep(2 + 3)
    stop.set()
    for t in normals:
        t.join()
    # The stalled connections were closed by the server (write timeout): reading drains to EOF.
    # A server that had not given up would send the whole answer and keep the connection open
    # (keep-alive): recv would then time out instead of reaching EOF.
    t_drain = time.time()
    closed, got = 0, []
    for s in stalled:
        s.settimeout(10)
        n = 0
        try:
            while True:
                b = s.recv(1 << 20)
                if not b:
                    closed += 1
                    break
                n += len(b)
        except socket.timeout:
            pass
        except OSError:
            closed += 1  # reset by the server: also closed
        got.append(n)
        s.close()
    t_drain = time.time() - t_drain
    check(closed == 4, "only %d/4 stalled readers were closed by the server" % closed)
    full_size = len(json.dumps(json.loads(request(port, "POST", "/simulate", body=big_sim,
                                                  headers={"Content-Type": "application/json"})[2])))
    check(max(got) < full_size * 0.9, "a stalled reader received %d of ~%d bytes: not cut off" % (max(got), full_size))
    # Uploads whose client vanishes half-way through the body: nothing stored, nothing left.
    half_cut = 0
    base_stl = make_stl(20000)
    for i in range(10):
        body, ctype = multipart([("urdf", "robot.urdf", "application/xml", arm_urdf("halfup%d" % i, 1.0).encode()),
                                 ("mesh", "meshes/big.stl", "model/stl", base_stl)])
        s = socket.create_connection(("127.0.0.1", port), timeout=10)
        s.sendall(("POST /robots?name=halfup%d HTTP/1.1\r\nHost: x\r\nContent-Type: %s\r\nContent-Length: %d\r\n\r\n"
                   % (i, ctype, len(body))).encode() + body[:len(body) // 2])
        if i % 2:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
        s.close()
        half_cut += 1
    time.sleep(0.5)
    st, _, body = request(port, "GET", "/robots")
    check(st == 200 and not [r for r in json.loads(body)["robots"] if r["name"].startswith("halfup")],
          "an upload whose client vanished half-way is listed")
    check(temps(data) == [], "temps left by cut uploads: %s" % temps(data))
    check(not bad, "; ".join(bad[:5]))
    check(srv.alive(), "the server died")
    st, _, _ = request(port, "GET", "/healthz")
    check(st == 200, "healthz after the disconnects: %d" % st)
    # A big answer still comes out whole for a client that reads it.
    st, _, body = request(port, "POST", "/inverse-dynamics", body=big_batch, headers={"Content-Type": "application/json"})
    check(st == 200 and len(json.loads(body)["results"]) == 10000, "a full 10,000-state batch after the disconnects failed")
    srv.stop()
    text = srv.log_text()
    crashes = crash_lines(text)
    check(not crashes, "crash lines in the log: %s" % crashes[:3])
    counts = status_counts(text)
    fivexx = {k: v for k, v in counts.items() if k.startswith("5")}
    check(not fivexx, "5xx answers in the access log: %s" % fivexx)
    return ("%d big answers (12,000-step Panda simulations, ~9 MB; 10,000-state batches) cut after 64 bytes "
            "(half RST, half FIN) + 4 clients that stopped reading (closed by --write-timeout 2 after at most %.1f of %.1f MB, drained "
            "in %.1f s): "
            "%d uploads cut half-way through the body (nothing stored, no temp); "
            "%d concurrent normal requests all 200, no 5xx in the access log (%s), server up; %.1f s"
            % (cut[0], max(got) / 1e6, full_size / 1e6, t_drain, half_cut, ok[0], counts, time.time() - t0))


# ------------------------------------------------------------------------------ case 4 ----
class SlowClients:
    """n sockets sending one byte each per `interval` (headers, or the body after the headers)."""

    def __init__(self, port, n, interval=0.5, body_half=True):
        self.socks, self.streams = [], []
        for i in range(n):
            s = socket.create_connection(("127.0.0.1", port), timeout=5)
            s.setblocking(False)
            self.socks.append(s)
            if body_half and i % 2:  # full headers at once, then the body a byte at a time
                s.send(b"POST /inverse-dynamics HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                       b"Content-Length: 100000\r\n\r\n")
                self.streams.append(b" " * 100000)
            else:
                self.streams.append(b"GET /healthz HTTP/1.1\r\nHost: x\r\nX-Slow: " + b"a" * 8000)
        self.pos = [0] * n
        self.closed = [None] * n  # time each was cut off
        self.t0 = time.time()
        self.interval = interval
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.run)
        self.thread.start()

    def run(self):
        while not self.stop.wait(self.interval):
            for i, s in enumerate(self.socks):
                if self.closed[i] is not None:
                    continue
                try:
                    r, _, _ = select.select([s], [], [], 0)
                    if r:  # the server answered (408/400) or closed: either way we were cut off
                        s.recv(4096)
                        self.closed[i] = time.time() - self.t0
                        continue
                    s.send(self.streams[i][self.pos[i]:self.pos[i] + 1])
                    self.pos[i] += 1
                except OSError:
                    self.closed[i] = time.time() - self.t0

    def n_closed(self):
        return sum(1 for c in self.closed if c is not None)

    def close(self):
        self.stop.set()
        self.thread.join()
        for s in self.socks:
            s.close()


OTHER_CLIENT = "127.0.0.2"  # a second client address on the loopback (127.0.0.0/8)


def timed_requests(port, n, timeout, source=None):
    """n sequential GET /robots on fresh connections: (number of 200s, worst latency or None)."""
    ok, worst = 0, 0.0
    for _ in range(n):
        t = time.time()
        try:
            st, _, _ = request(port, "GET", "/robots", timeout=timeout, source=source)
        except OSError:
            return ok, None
        if st == 200:
            ok += 1
        worst = max(worst, time.time() - t)
    return ok, worst


def start_nginx(args, backend_port):
    work = os.path.join(args.work, "nginx")
    os.makedirs(work, exist_ok=True)
    port = free_port()
    conf = os.path.join(work, "nginx.conf")
    with open(conf, "w") as f:
        f.write("""worker_processes 1;
pid %(w)s/nginx.pid;
error_log %(w)s/error.log warn;
events { worker_connections 1024; }
http {
  access_log off;
  client_body_temp_path %(w)s/body; proxy_temp_path %(w)s/proxy; fastcgi_temp_path %(w)s/fastcgi;
  uwsgi_temp_path %(w)s/uwsgi; scgi_temp_path %(w)s/scgi;
  client_max_body_size 64m;
  client_header_timeout 3s;   # whole header within 3 s (deploy/nginx.conf: 10s)
  client_body_timeout 3s;     # between two body reads
  upstream chaindyn { server 127.0.0.1:%(b)d; keepalive 16; }
  server {
    listen 127.0.0.1:%(p)d;
    location / { proxy_pass http://chaindyn; proxy_http_version 1.1; proxy_set_header Connection ""; }
  }
}
""" % {"w": work, "b": backend_port, "p": port})
    subprocess.run([args.nginx, "-c", conf, "-p", work], check=True)
    for _ in range(100):
        try:
            if request(port, "GET", "/healthz", timeout=2)[0] == 200:
                return port, os.path.join(work, "nginx.pid")
        except OSError:
            time.sleep(0.05)
    raise CaseFailed("nginx never answered")


def case_slow(args):
    t0 = time.time()
    data = os.path.join(args.work, "slow-data")
    os.makedirs(data)
    notes = []
    rt = 2  # --read-timeout for this case
    # 4a. A header that stops half-way is cut off after --header-timeout (the poll() front holds
    #     it, not a worker: the whole header must arrive within that time).
    srv = Server(args.server, args.work, "slow", data, threads=128,
                 extra=["--read-timeout", str(rt), "--header-timeout", str(rt), "--max-body-bytes", str(1 << 20),
                        # every client here is 127.0.0.1: room for the burst of 200 below
                        "--max-client-connections", "256"]).start()
    s = socket.create_connection(("127.0.0.1", srv.port))
    s.sendall(b"GET /healthz HTTP/1.1\r\nHo")
    s.settimeout(rt + 5)
    t = time.time()
    try:
        s.recv(4096)
    except socket.timeout:
        raise CaseFailed("a stalled header was not cut off within --header-timeout %d + 5 s" % rt)
    except OSError:
        pass
    cut_after = time.time() - t
    s.close()
    check(cut_after < rt + 2, "stalled header cut off after %.1f s (header timeout %d s)" % (cut_after, rt))
    notes.append("stalled header cut off after %.1f s (--header-timeout %d)" % (cut_after, rt))
    # 4e. Oversized: a body over --max-body-bytes is refused before it is read, a huge header too.
    st, h, body = request(srv.port, "POST", "/inverse-dynamics", body=b"x" * (2 << 20),
                          headers={"Content-Type": "application/json"})
    problem(st, h, body, 413)
    st, _, _ = request(srv.port, "GET", "/robots", headers={"X-Big": "a" * 20000})
    check(st in (400, 413, 431), "a 20 KB header answered %d" % st)
    notes.append("2 MB body over --max-body-bytes 1 MB: 413 problem document; 20 KB header: %d" % st)
    # 4f. A burst of 200 connections at once is accepted (httplib's own listen backlog is 5; the
    #     server widens it), every one answered.
    backlog = "unknown: no ss"
    if shutil.which("ss"):
        out = subprocess.run(["ss", "-Hltn", "sport = :%d" % srv.port], capture_output=True, text=True).stdout.split()
        backlog = int(out[2]) if len(out) > 2 else -1
        check(backlog >= 128, "listen backlog %d (ss -ltn Send-Q): not widened" % backlog)
    socks = []
    for _ in range(200):
        c = socket.socket()
        c.setblocking(False)
        c.connect_ex(("127.0.0.1", srv.port))
        socks.append(c)
    t = time.time()
    answered = 0
    for c in socks:
        c.setblocking(True)
        c.settimeout(10)
        try:
            c.sendall(b"GET /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
            if c.recv(64).startswith(b"HTTP/1.1 200"):
                answered += 1
        except OSError:
            pass
        c.close()
    check(answered == 200, "a burst of 200 connections: only %d answered 200" % answered)
    notes.append("burst of 200 connections at once: 200/200 answered in %.2f s (listen backlog %s)"
                 % (time.time() - t, backlog))
    # 4b. 80 slowloris clients (a byte a second: never silent for --read-timeout) below --threads 128.
    # The normal client has its own address (127.0.0.2): the slow ones' address may hold only
    # --max-client-workers workers, and its further requests wait for those.
    slow = SlowClients(srv.port, 80)
    time.sleep(1.5)
    ok, worst = timed_requests(srv.port, 20, timeout=5, source=OTHER_CLIENT)
    watch = 3 * rt
    time.sleep(max(0.0, watch - (time.time() - slow.t0)))
    still = 80 - slow.n_closed()
    early = [i for i, c in enumerate(slow.closed) if c is not None and slow.pos[i] == 0 and i % 2 == 0]
    check(not early, "%d slow clients were cut before sending a byte (connection refused/reset)" % len(early))
    if os.environ.get("FAULTS_DEBUG"):
        log("    cut (index, s, bytes sent): %s" % [(i, round(c, 1), slow.pos[i]) for i, c in enumerate(slow.closed) if c is not None])
    slow.close()
    check(ok == 20, "with 80 slow clients and --threads 128 only %d/20 normal requests of another address succeeded" % ok)
    notes.append("80 slow clients (a byte every 0.5 s, half headers, half bodies) with --threads 128: 20/20 normal requests "
                 "200, worst %.0f ms; %d/80 slow clients still connected after %.0f s (a byte more often than "
                 "--read-timeout never trips it: it bounds each read, not the request)" % (worst * 1e3, still, watch))
    srv.stop()
    # 4c. The same 80 with --threads 16, connected directly. The slow bodies' address may keep only
    #     a quarter of the workers (--max-client-workers 0 = threads / 4 = 4), and each slow body
    #     only until its progress deadline (--body-timeout 2 s, then --min-body-rate): 408, closed.
    srv = Server(args.server, args.work, "slow16", data, threads=16,
                 extra=["--read-timeout", str(rt), "--body-timeout", str(rt)]).start()
    slow = SlowClients(srv.port, 80)
    time.sleep(1.5)
    ok, worst = timed_requests(srv.port, 5, timeout=4, source=OTHER_CLIENT)
    time.sleep(max(0.0, 3 * rt - (time.time() - slow.t0)))
    body_cut = [c for i, c in enumerate(slow.closed) if c is not None and i % 2 == 1]
    slow.close()
    check(ok == 5 and worst is not None and worst < 1.0,
          "with 80 slow clients and --threads 16 another address got %d/5 answers (worst %s s)" % (ok, worst))
    # The address's 4 workers take 4 slow bodies at a time (the others wait in the front, unread,
    # holding no worker): each is cut ~--body-timeout after its worker took it.
    check(len(body_cut) >= 4 and min(body_cut) < rt + 1.5,
          "%d/40 slow bodies cut within %d s, the first after %s s (--body-timeout %d)"
          % (len(body_cut), 3 * rt, min(body_cut) if body_cut else None, rt))
    t = time.time()
    ok2, worst2 = timed_requests(srv.port, 5, timeout=10)
    check(ok2 == 5, "after the slow clients left, only %d/5 requests succeeded" % ok2)
    notes.append("80 slow clients with --threads 16 direct: 5/5 requests of another address 200, worst %.0f ms; "
                 "%d/40 slow bodies cut (408) within %d s, 4 at a time (the address's share of workers), the first "
                 "after %.1f s (--body-timeout %d); once they left, 5/5 requests of their address 200 within %.1f s"
                 % (worst * 1e3, len(body_cut), 3 * rt, min(body_cut), rt, time.time() - t))
    # 4d. The mitigation: nginx in front (as deploy/nginx.conf) buffers whole requests, cuts slow
    #     headers off after client_header_timeout, and the 16 backend threads stay free.
    if not args.nginx:
        notes.append("SKIP nginx mitigation: nginx not installed")
    else:
        nport, npid = start_nginx(args, srv.port)
        try:
            slow = SlowClients(nport, 80)
            time.sleep(1.5)
            ok, worst = timed_requests(nport, 20, timeout=5)
            time.sleep(max(0.0, 5.0 - (time.time() - slow.t0)))
            cut = slow.n_closed()
            hdr_cut = [c for i, c in enumerate(slow.closed) if c is not None and i % 2 == 0]
            slow.close()
        finally:
            with open(npid) as f:
                os.kill(int(f.read().strip()), signal.SIGTERM)
        check(ok == 20, "through nginx with 80 slow clients only %d/20 normal requests succeeded" % ok)
        check(len(hdr_cut) == 40, "nginx cut off only %d/40 slow-header clients within 5 s" % len(hdr_cut))
        notes.append("80 slow clients through nginx (client_header_timeout 3s, client_body_timeout 3s) in front of "
                     "--threads 16: 20/20 normal requests 200, worst %.0f ms; nginx cut %d/40 slow headers (after "
                     "%.1f-%.1f s), %d/40 slow bodies still open (nginx buffers them; the backend never "
                     "sees them)" % (worst * 1e3, len(hdr_cut), min(hdr_cut), max(hdr_cut), 40 - (cut - len(hdr_cut))))
    check(srv.alive(), "server died")
    srv.stop()
    crashes = crash_lines(srv.log_text())
    check(not crashes, "crash lines in the log: %s" % crashes[:3])
    for n in notes:
        log("  " + n)
    return "%d checks; %.1f s" % (len(notes), time.time() - t0)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--server", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--tmpfs", default="")
    ap.add_argument("--nginx", default="")
    ap.add_argument("--cases", default="1,2,3,4")
    ap.add_argument("--rounds", type=int, default=4)
    ap.add_argument("--sim-steps", type=int, default=8000)
    ap.add_argument("--disconnects", type=int, default=10)
    ap.add_argument("--seed", type=int, default=int(time.time()))
    args = ap.parse_args()
    log("faults: seed %d (rerun with --seed %d)" % (args.seed, args.seed))
    cases = {"1": ("kill -9 during writes", case_kill), "2": ("disk full", case_disk_full),
             "3": ("client disconnects mid-response", case_disconnect), "4": ("slow and oversized requests", case_slow)}
    try:
        run_cases(args, cases)
    finally:
        for srv in ALL_SERVERS:
            srv.kill9()
    sys.exit(1 if FAILED else 0)


FAILED = []


def run_cases(args, cases):
    for c in args.cases.split(","):
        title, fn = cases[c]
        log("--- case %s: %s" % (c, title))
        try:
            text = fn(args)
            if text is None:
                log("SKIP case %s (%s): no tmpfs (needs root and mount -t tmpfs) ********" % (c, title))
            else:
                log("PASS case %s (%s): %s" % (c, title, text))
        except Exception as e:  # noqa: BLE001
            FAILED.append(c)
            log("FAIL case %s (%s): %s" % (c, title, e))


if __name__ == "__main__":
    main()
