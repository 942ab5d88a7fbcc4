"""The OpenAPI document is the contract: every real answer conforms to /openapi.json.

Two real servers (tests/python/conftest.py: the bundled robots plus `planar2r`, the book's
planar 2R arm that docs/bad-input.md uses; one of them with the API key `bad-input-key`) are
sent
- every route's example (the curl lines of GET /, BASE the server; ID a simulation made first),
- every JSON sample request of docs/api.md that is complete (no `...`), and a few exchanges the
  examples do not reach (a job's record, a listing, ?fields=, a controller with its own model),
- every row of the bad-input table (docs/bad-input.md), as raw bytes over a socket,
and each answer is checked against /openapi.json: its status is one the operation lists, its
Content-Type one the response lists, its body valid against the response's schema (JSON Schema
2020-12, python3-jsonschema's Draft202012Validator; a problem document's `type` must be one of
the types the status lists), and each of the API's own headers it carries (Location,
Chaindyn-Warnings, Retry-After, Allow, WWW-Authenticate) is declared by the response. Answers
to no operation (an unknown path, a method the path lacks) must be problem documents.
"""
import gzip
import html
import io
import json
import os
import re
import shlex
import shutil
import socket
import tarfile
import time
import urllib.parse
from pathlib import Path

import pytest

jsonschema = pytest.importorskip("jsonschema", reason="python3-jsonschema (scripts/install-deps.sh)")
from jsonschema import Draft202012Validator, RefResolver  # noqa: E402

from conftest import ROOT, Server  # noqa: E402

DOCUMENTED_HEADERS = ("location", "chaindyn-warnings", "retry-after", "allow", "www-authenticate")
BOUNDARY = "chaindyn-bad-input-boundary"
KEY = "bad-input-key"


def planar2r_urdf():
    """tests/api/test_server.hpp Planar2R(): the book's planar 2R arm (8.1.1), point masses."""
    def link(name, m, x):
        i = "0.000000001"
        return (f'<link name="{name}"><inertial><origin xyz="{x:f} 0 0"/><mass value="{m:f}"/>'
                f'<inertia ixx="{i}" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/></inertial>'
                f'<visual><origin xyz="{x / 2:f} 0 0"/><geometry><box size="{x:f} 0.04 0.04"/></geometry>'
                '</visual></link>')
    lim = '<limit lower="-3" upper="3" effort="50" velocity="5"/>'
    return ('<?xml version="1.0"?><robot name="planar2r"><link name="base"/>' + link("link1", 1.3, 0.7) +
            link("link2", 0.9, 0.5) + '<link name="tool"/>'
            '<joint name="shoulder" type="revolute"><parent link="base"/><child link="link1"/>'
            f'<origin xyz="0 0 0"/><axis xyz="0 0 1"/>{lim}</joint>'
            '<joint name="elbow" type="revolute"><parent link="link1"/><child link="link2"/>'
            f'<origin xyz="0.700000 0 0"/><axis xyz="0 0 1"/>{lim}</joint>'
            '<joint name="tool_joint" type="fixed"><parent link="link2"/><child link="tool"/>'
            '<origin xyz="0.500000 0 0"/></joint></robot>')


@pytest.fixture(scope="module")
def robots_dir(tmp_path_factory):
    # A copy (hard links where possible), as tests/api/test_server.hpp makes: symlinks would
    # move where a package:// or ../ mesh path resolves to.
    d = tmp_path_factory.mktemp("robots") / "robots"
    try:
        shutil.copytree(ROOT / "robots", d, copy_function=os.link)
    except OSError:
        shutil.rmtree(d, ignore_errors=True)
        shutil.copytree(ROOT / "robots", d)
    (d / "planar2r.urdf").write_text(planar2r_urdf())
    return d


@pytest.fixture(scope="module")
def servers(tmp_path_factory, robots_dir):
    plain = Server(tmp_path_factory.mktemp("contract"), robots=robots_dir)
    keyed = None
    try:
        keyed = Server(tmp_path_factory.mktemp("contract-key"), "--api-key", KEY, robots=robots_dir)
        yield plain, keyed
    finally:
        plain.stop()
        if keyed:
            keyed.stop()


# ------------------------------------------------------------------------ raw HTTP ----
class Answer:
    def __init__(self, status, headers, body):
        self.status, self.headers, self.body = status, headers, body

    def header(self, name):
        return self.headers.get(name.lower())


def exchange(url, request: bytes, timeout=120):
    port = urllib.parse.urlsplit(url).port
    with socket.create_connection(("127.0.0.1", port), timeout=timeout) as s:
        try:
            s.sendall(request)
        except (BrokenPipeError, ConnectionResetError):
            pass  # the server may answer and close before reading everything
        data = b""
        need = None
        head_end = -1
        while True:
            try:
                k = s.recv(65536)
            except ConnectionResetError:
                break
            if not k:
                break
            data += k
            if head_end < 0:
                head_end = data.find(b"\r\n\r\n")
                if head_end >= 0:
                    m = re.search(rb"\r\ncontent-length:\s*(\d+)", data[:head_end].lower())
                    if m:
                        need = head_end + 4 + int(m.group(1))
            if need is not None and len(data) >= need:
                break
    assert head_end >= 0, f"no complete answer: {data[:200]!r}"
    lines = data[:head_end].decode("latin-1").split("\r\n")
    status = int(lines[0].split()[1])
    headers = {}
    for h in lines[1:]:
        name, _, value = h.partition(":")
        headers[name.strip().lower()] = value.strip()
    body = data[head_end + 4:need] if need is not None else data[head_end + 4:]
    if headers.get("transfer-encoding", "").lower() == "chunked":
        body = dechunk(body)
    if headers.get("content-encoding") == "gzip":
        body = gzip.decompress(body)
    return Answer(status, headers, body)


def dechunk(b):
    out = b""
    while b:
        size_line, _, rest = b.partition(b"\r\n")
        n = int(size_line.split(b";")[0], 16)
        if n == 0:
            break
        out += rest[:n]
        b = rest[n + 2:]
    return out


def http_request(method, path, headers=(), body=b"", content_type=None):
    req = f"{method} {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n".encode("latin-1")
    for h in headers:
        req += h.encode("latin-1") + b"\r\n"
    if content_type and body:
        req += f"Content-Type: {content_type}\r\n".encode()
    if body or method in ("POST", "PUT", "PATCH"):
        req += f"Content-Length: {len(body)}\r\n".encode()
    return req + b"\r\n" + body


# ---------------------------------------------------------------------- the contract ----
class Contract:
    def __init__(self, doc):
        self.doc = doc
        self.resolver = RefResolver.from_schema(doc)
        self.templates = []
        for template, item in doc["paths"].items():
            rx = "^" + re.sub(r"\\\{[a-z_]+\\\}", "[^/]+", re.escape(template)) + "$"
            self.templates.append((re.compile(rx), template, item))
        self.checked = 0

    def validate(self, schema, instance, where):
        v = Draft202012Validator(schema, resolver=self.resolver)
        errors = sorted(v.iter_errors(instance), key=lambda e: list(e.absolute_path))
        assert not errors, where + ": the body does not conform to /openapi.json:\n" + "\n".join(
            f"  at /{'/'.join(map(str, e.absolute_path))}: {e.message[:300]}" for e in errors[:8])

    def problem(self, a, where, types=None):
        ct = (a.header("content-type") or "").split(";")[0]
        assert ct == "application/problem+json", f"{where}: {a.status} answered as {ct!r}"
        body = json.loads(a.body)
        self.validate({"$ref": "#/components/schemas/Problem"}, body, where)
        if types is not None:
            assert body["type"] in types, f"{where}: problem type {body['type']} not listed for {a.status}: {types}"

    def check(self, method, target, a, where):
        """The answer `a` to `method target` conforms to the document."""
        self.checked += 1
        where = f"{where}: {method} {target[:120]} -> {a.status}"
        path = urllib.parse.urlsplit(target).path
        item = next((it for rx, _, it in self.templates if rx.match(path)), None)
        op_method = "get" if method == "HEAD" else method.lower()
        if item is None or op_method not in item:
            # No operation answers this: an unknown path or method, or the HTTP layer refused the
            # request before routing. Problems all the same, declared in the document's info.
            assert a.status in self.doc["x-unrouted-statuses"], f"{where}: status of no operation"
            self.problem(a, where)
            return
        op = item[op_method]
        responses = op["responses"]
        assert str(a.status) in responses, f"{where}: status {a.status} not listed (lists {sorted(responses)})"
        resp = responses[str(a.status)]
        declared = {h.lower() for h in resp.get("headers", {})}
        for h in DOCUMENTED_HEADERS:
            if a.header(h) is not None and not (h == "allow" and method == "OPTIONS"):
                assert h in declared, f"{where}: header {h} sent but not declared by the response"
        if a.status == 204 or method == "HEAD" or not a.body:
            return
        ct = (a.header("content-type") or "").split(";")[0].strip()
        content = resp.get("content", {})
        assert ct in content, f"{where}: Content-Type {ct!r} not listed (lists {sorted(content)})"
        schema = content[ct].get("schema")
        if ct.endswith("json") and schema is not None:
            body = json.loads(a.body)
            self.validate(schema, body, where)
            if ct == "application/problem+json":
                enum = resp.get("x-problem-types")
                assert enum, f"{where}: the response lists no problem types"
                assert body["type"].rsplit(":", 1)[-1] in enum, \
                    f"{where}: problem type {body['type']} not among {enum}"


@pytest.fixture(scope="module")
def contract(servers):
    plain, _ = servers
    a = exchange(plain.url, http_request("GET", "/openapi.json"))
    assert a.status == 200
    doc = json.loads(a.body)
    Draft202012Validator.check_schema({"$defs": doc["components"]["schemas"]})
    return Contract(doc)


def simulate(url, body):
    a = exchange(url, http_request("POST", "/simulate", body=json.dumps(body).encode(),
                                   content_type="application/json"))
    return a, (json.loads(a.body) if a.body else None)


# ------------------------------------------------------------------- route examples ----
def route_examples(url):
    """(method, path, example) of every row of GET /."""
    a = exchange(url, http_request("GET", "/"))
    page = a.body.decode()
    rows = re.findall(r"<tr><td><code>(\w+) ([^<]+)</code></td><td>.*?<pre>(.*?)</pre>", page, re.S)
    assert len(rows) >= 20, page[:500]
    return [(m, html.unescape(p), html.unescape(e)) for m, p, e in rows]


def curl_to_request(example, base, sim_id, tmp):
    """The request a curl line of GET / sends, or None for a line that is not curl."""
    words = shlex.split(re.sub(r"http://127\.0\.0\.1(:\d+)?", "BASE", example))
    if words[0] == "open":  # "open BASE/... in a browser": the browser's GET
        return "GET", words[1].replace("BASE", "").replace("ID", sim_id), [], b""
    if words[0] != "curl":
        return None
    method, headers, body, target = None, [], None, None
    i = 1
    while i < len(words):
        w = words[i]
        if w == "-X":
            method = words[i + 1]
            i += 2
        elif w == "-H":
            headers.append(words[i + 1])
            i += 2
        elif w in ("-d", "--data-binary"):
            data = words[i + 1]
            body = (tmp / data[1:]).read_bytes() if data.startswith("@") else data.encode()
            i += 2
        elif w == "-o":
            i += 2
        elif w.startswith("BASE"):
            target = w[4:] or "/"
            i += 1
        else:
            i += 1
    target = target.replace("/ID", "/" + sim_id)
    method = method or ("POST" if body is not None else "GET")
    return method, target, headers, body or b""


def kortex_archive(tmp):
    """The upload example's package: its URDF path inside a .tar.gz (the planar arm's URDF)."""
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w:gz") as t:
        data = planar2r_urdf().replace('name="planar2r"', 'name="gen3"').encode()
        info = tarfile.TarInfo("kortex_description/robots/gen3.urdf")
        info.size = len(data)
        t.addfile(info, io.BytesIO(data))
    (tmp / "kortex.tar.gz").write_bytes(buf.getvalue())


def test_every_route_example_conforms(servers, contract, tmp_path):
    plain, _ = servers
    a, sim = simulate(plain.url, {"robot": "planar2r", "q0": [0.1, 0.2], "dt": 0.01, "steps": 10})
    assert a.status == 200
    kortex_archive(tmp_path)
    seen = set()
    for method, path, example in route_examples(plain.url):
        sim_id = sim["id"]
        if method == "DELETE" and path.startswith("/simulations"):  # delete one of its own
            sim_id = simulate(plain.url, {"robot": "planar2r", "q0": [0, 0], "dt": 0.01, "steps": 2})[1]["id"]
        req = curl_to_request(example, plain.url, sim_id, tmp_path)
        assert req is not None, f"{method} {path}: the example is neither curl nor open: {example}"
        m, target, headers, body = req
        assert m == method, f"{method} {path}: the example sends {m}: {example}"
        ans = exchange(plain.url, http_request(m, target, headers, body))
        assert ans.status < 400 or (m == "DELETE" and ans.status == 404), \
            f"{method} {path}: the example fails with {ans.status}: {ans.body[:300]!r}"
        contract.check(m, target, ans, "route example")
        seen.add((method, path))
    assert len(seen) == sum(len(v) for v in contract.doc["paths"].values()), "a route without an example"


def api_md_samples():
    """The complete JSON request samples of docs/api.md: (route, body) under a `### POST /x` heading."""
    text = (ROOT / "docs" / "api.md").read_text()
    out = []
    for m in re.finditer(r"^### `POST (/[a-z-]+)`\n(.*?)(?=^### )", text, re.S | re.M):
        for block in re.findall(r"```json\n(.*?)```", m.group(2), re.S):
            req = block.split("\n->")[0].strip()
            if "..." in req:
                continue
            out.append((m.group(1), json.loads(req)))
    return out


def test_api_md_samples_conform(servers, contract):
    plain, _ = servers
    samples = api_md_samples()
    assert samples, "docs/api.md has no complete JSON sample"
    for route, body in samples:
        a = exchange(plain.url, http_request("POST", route, body=json.dumps(body).encode(),
                                             content_type="application/json"))
        assert a.status == 200, f"docs/api.md sample for {route}: {a.status} {a.body[:300]!r}"
        contract.check("POST", route, a, "docs/api.md sample")


# The /simulate sample of docs/api.md with its placeholders filled for the Panda (9 joints), and
# runs that reach every field the answer can carry: events, warnings, a controller's reference
# and error, a run that fails, a job's record while it runs and when done, a listing, ?fields=.
PANDA_Q = [0, -0.3, 0, -2.0, 0, 1.8, 0.8, 0.02, 0.02]


def test_simulate_exchanges_conform(servers, contract):
    plain, _ = servers
    u = plain.url
    full = {"robot": "panda", "q0": PANDA_Q, "qd0": [0] * 9, "dt": 0.001, "duration": 0.05,
            "integrator": "rk4", "dynamics": "aba", "gravity": [0, 0, -9.81], "f_tip": [0] * 6,
            "record_every": 1, "joint_friction": True, "joint_limits": "enforce", "restitution": 0,
            "torques": {"constant": [0] * 9}, "async": False,
            "render": {"fps": 30, "width": 64, "height": 48,
                       "camera": {"position": [2, 1.5, 1.2], "target": [0, 0, 0.4], "up": [0, 0, 1],
                                  "fov_deg": 40}}}
    bodies = [
        full,
        {"robot": "planar2r", "q0": [2.9, 0], "qd0": [5, 0], "dt": 0.01, "steps": 40, "restitution": 0.5},
        {"robot": "planar2r", "q0": [0, 0], "dt": 0.01, "steps": 20,
         "torques": {"table": {"t": [0, 0.1], "tau": [[0, 0], [1, 1]]}}},
        {"robot": "planar2r", "q0": [0, 0], "dt": 0.01, "steps": 20, "joint_limits": "ignore",
         "torques": {"controller": {"kind": "computed_torque", "goal": [0.5, 0.2], "duration": 0.2,
                                    "kp": 100, "ki": 0, "kd": 20, "gravity_compensation": True,
                                    "model": {"robot": "planar2r", "gravity": [0, 0, -9.81]}}}},
        {"robot": "planar2r", "q0": [0, 0], "dt": 0.01, "steps": 20,
         "torques": {"controller": {"kind": "pd", "goal": [0.5, 0.2]}}},
        {"robot": "panda", "q0": PANDA_Q, "dt": 0.1, "steps": 30, "joint_limits": "ignore"},
        {"robot": "planar2r", "q0": [0, 0], "dt": 0.01, "steps": 5, "torques": {"constant": [1e300, 0]}},
    ]
    ids = []
    for b in bodies:
        a, answer = simulate(u, b)
        assert a.status in (200, 422), f"{b}: {a.status} {a.body[:300]!r}"
        contract.check("POST", "/simulate", a, "simulate " + json.dumps(b)[:80])
        if a.status == 200:
            ids.append(answer["id"])
    # A job: its record while queued or running, then done; the listing; ?fields=.
    a, job = simulate(u, {"robot": "panda", "q0": PANDA_Q, "dt": 0.0005, "duration": 20, "async": True})
    assert a.status == 202
    contract.check("POST", "/simulate", a, "async")
    g = exchange(u, http_request("GET", job["url"]))
    contract.check("GET", job["url"], g, "job record")
    lst = exchange(u, http_request("GET", "/simulations?limit=3"))
    contract.check("GET", "/simulations?limit=3", lst, "listing")
    nxt = json.loads(lst.body)["next"]
    if nxt:
        contract.check("GET", nxt, exchange(u, http_request("GET", nxt)), "next page")
    d = exchange(u, http_request("DELETE", job["url"]))
    contract.check("DELETE", job["url"], d, "cancel")
    g = exchange(u, http_request("GET", job["url"]))
    contract.check("GET", job["url"], g, "cancelled or gone")
    for i in ids:
        for q in ("", "?fields=t,q", "?fields=energy,qd,qdd,tau", "?fields=bogus"):
            t = f"/simulations/{i}{q}"
            contract.check("GET", t, exchange(u, http_request("GET", t)), "get result")
        t = f"/simulations/{i}/plot.svg"
        contract.check("GET", t, exchange(u, http_request("GET", t)), "plot")
    # The keyed server: without the key 401, with it the answer.
    _, keyed = servers
    for hdr in ([], [f"Authorization: Bearer {KEY}"], ["Authorization: Bearer wrong-key"]):
        a = exchange(keyed.url, http_request("POST", "/mass-matrix", hdr,
                                             b'{"robot":"planar2r","q":[0,0]}', "application/json"))
        contract.check("POST", "/mass-matrix", a, "api key " + repr(hdr))


# ---------------------------------------------------------------- the bad-input table ----
def split_cells(line):
    cells, cur, i = [], "", 0
    while i < len(line):
        if line[i] == "\\" and i + 1 < len(line) and line[i + 1] == "|":
            cur += "|"
            i += 2
            continue
        if line[i] == "|":
            cells.append(cur)
            cur = ""
        else:
            cur += line[i]
        i += 1
    cells.append(cur)
    if cells and not cells[0].strip():
        cells = cells[1:]
    if cells and not cells[-1].strip():
        cells = cells[:-1]
    out = []
    for c in cells:
        c = c.strip()
        if len(c) >= 2 and c[0] == "`" and c[-1] == "`":
            c = c[1:-1]
        out.append(c)
    return out


def bad_input_rows():
    rows, in_table = [], False
    for n, line in enumerate((ROOT / "docs" / "bad-input.md").read_text().splitlines(), 1):
        if not line.startswith("|"):
            if in_table and rows:
                break
            continue
        cells = split_cells(line)
        if not in_table:
            if [c.lower() for c in cells][:2] == ["id", "input"]:
                in_table = True
            continue
        if "---" in cells[0]:
            continue
        rows.append(dict(zip(["id", "input", "method", "path", "headers", "body", "status", "type", "pointer",
                              "detail"], cells), line=n))
    assert len(rows) >= 60
    return rows


def expand(s):
    return re.sub(r"\$\((\d+)\*(.*?)\)\$", lambda m: m.group(2) * int(m.group(1)), s)


def multipart(spec):
    out = b""
    for part in spec.split(" ++ "):
        head, _, content = part.strip().partition("=")
        name, _, filename = head.partition(";")
        out += f'--{BOUNDARY}\r\nContent-Disposition: form-data; name="{name}"'.encode()
        if filename:
            out += f'; filename="{filename}"'.encode()
        out += b"\r\nContent-Type: application/octet-stream\r\n\r\n" + content.encode("utf-8", "surrogateescape")
        out += b"\r\n"
    return out + f"--{BOUNDARY}--\r\n".encode()


def row_request(row, sim_id):
    """The raw bytes of a row (tests/api/bad_input_test.cpp BuildRequest, the same notation)."""
    path = expand(row["path"]).replace("{sim}", sim_id)
    body, is_multipart = b"", False
    if row["body"] != "-":
        b = expand(row["body"])
        if b.startswith("hex:"):
            body = bytes.fromhex(re.sub(r"\s", "", b[4:]))
        elif b.startswith("multipart:"):
            body, is_multipart = multipart(b[10:]), True
        else:
            body = b.encode("utf-8", "surrogateescape")
    headers, keyed, no_ct, has_ct, has_len, chunked = [], False, False, False, False, False
    if row["headers"] != "-":
        hs = re.sub(r"\\x([0-9a-fA-F]{2})", lambda m: chr(int(m.group(1), 16)), expand(row["headers"]))
        for h in hs.split("<br>"):
            h = h.strip()
            if h == "@server=api-key":
                keyed = True
            elif h == "@no-content-type":
                no_ct = True
            elif h:
                lo = h.lower()
                has_ct |= lo.startswith("content-type:")
                has_len |= lo.startswith("content-length:")
                chunked |= lo.startswith("transfer-encoding:") and "chunked" in lo
                headers.append(h)
    req = f"{row['method']} {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n".encode("utf-8", "surrogateescape")
    for h in headers:
        req += h.encode("latin-1", "ignore") + b"\r\n"
    if not has_ct and not no_ct and body:
        req += (f"Content-Type: multipart/form-data; boundary={BOUNDARY}\r\n" if is_multipart
                else "Content-Type: application/json\r\n").encode()
    if chunked:
        req += b"\r\n"
        for at in range(0, len(body), 1 << 20):
            piece = body[at:at + (1 << 20)]
            req += f"{len(piece):x}\r\n".encode() + piece + b"\r\n"
        return req + b"0\r\n\r\n", keyed, path
    if not has_len and (body or row["method"] in ("POST", "PUT", "PATCH")):
        req += f"Content-Length: {len(body)}\r\n".encode()
    return req + b"\r\n" + body, keyed, path


def test_every_bad_input_answer_conforms(servers, contract):
    plain, keyed = servers
    a, sim = simulate(plain.url, {"robot": "planar2r", "q0": [0.1, 0.2], "dt": 0.01, "steps": 10})
    assert a.status == 200
    failures = []
    for row in bad_input_rows():
        req, use_key, path = row_request(row, sim["id"])
        server = keyed if use_key else plain
        ans = exchange(server.url, req)
        try:
            assert ans.status == int(row["status"]), f"status {ans.status}, the table says {row['status']}"
            contract.check(row["method"], path, ans, f"docs/bad-input.md:{row['line']} {row['id']}")
        except AssertionError as e:
            failures.append(f"{row['id']}: {str(e)[:600]}")
    assert not failures, f"{len(failures)} rows do not conform:\n" + "\n".join(failures)
