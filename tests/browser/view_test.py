#!/usr/bin/python3
"""End-to-end test of GET /simulations/{id}/view, where the user sees it.

Starts the real chaindyn-server on a free port with a temp --data dir, POSTs a rendered Panda
simulation, loads the exact URL /simulations/{id}/view in headless chromium and checks:

  1. urls:       every URL the page names (<img src>, the script's frame list), resolved
                 against the page's own URL as a browser does (RFC 3986), is one the API
                 itself lists for this simulation and answers 200 with an image type;
  2. dom:        after chromium ran the page's script (--dump-dom), #frame and #plot point to
                 URLs the server answers 200, and #time reads "t = ... s";
  3. screenshot: the frame box (found by the renderer's background colour) shows one of the
                 server's frames (>= 97 % of its pixels within 12 per channel of that PNG,
                 fetched directly), which is a drawing and not a flat box, and outside it at
                 least 3 of the plot SVG's polyline stroke colours cover >= 100 pixels each.

usage: view_test.py [SERVER_BINARY]   (default: $CHAINDYN_SERVER, else build/server/chaindyn-server)
Exit 0 pass, 1 fail, 77 skip (chromium not installed). Set CHAINDYN_VIEW_KEEP=DIR to keep
the screenshot, DOM, page and logs there.
"""
import ctypes
import ctypes.util
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.parse
import urllib.request
from html.parser import HTMLParser
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SKIP = 77


class Failure(Exception):
    pass


def check(ok, message):
    if not ok:
        raise Failure(message)


# ---- PNG ---------------------------------------------------------------------------------------

class PngImage(ctypes.Structure):
    """libpng's png_image (png.h, the simplified API)."""
    _fields_ = [("opaque", ctypes.c_void_p), ("version", ctypes.c_uint32), ("width", ctypes.c_uint32),
                ("height", ctypes.c_uint32), ("format", ctypes.c_uint32), ("flags", ctypes.c_uint32),
                ("colormap_entries", ctypes.c_uint32), ("warning_or_error", ctypes.c_uint32),
                ("message", ctypes.c_char * 64)]


def decode_png(data):
    """PNG bytes -> numpy array (h, w, 3) of uint8, by the server's own runtime library, libpng16."""
    import numpy as np
    lib = ctypes.CDLL(ctypes.util.find_library("png16") or "libpng16.so.16")
    image = PngImage(version=1)  # PNG_IMAGE_VERSION
    if not lib.png_image_begin_read_from_memory(ctypes.byref(image), data, ctypes.c_size_t(len(data))):
        raise Failure(f"not a PNG: {image.message.decode()}")
    image.format = 3  # PNG_FORMAT_RGBA: 8-bit sRGB, any source colour type
    out = np.empty((image.height, image.width, 4), dtype=np.uint8)
    ok = lib.png_image_finish_read(ctypes.byref(image), None, out.ctypes.data_as(ctypes.c_void_p), 0, None)
    lib.png_image_free(ctypes.byref(image))
    check(ok, f"PNG decode failed: {image.message.decode()}")
    return out[:, :, :3]


# ---- HTTP and the server -----------------------------------------------------------------------

def http(method, url, body=None):
    """-> (status, content type, bytes); never raises on 4xx/5xx."""
    req = urllib.request.Request(url, method=method, data=None if body is None else json.dumps(body).encode())
    if body is not None:
        req.add_header("Content-Type", "application/json")
    try:
        with urllib.request.urlopen(req, timeout=60) as r:
            return r.status, r.headers.get("Content-Type", ""), r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.headers.get("Content-Type", ""), e.read()


def start_server(binary, tmp):
    log = open(tmp / "server.log", "w+b")
    env = {k: v for k, v in os.environ.items() if not k.startswith("CHAINDYN_")}
    proc = subprocess.Popen([str(binary), "--port", "0", "--host", "127.0.0.1", "--robots", str(ROOT / "robots"),
                             "--data", str(tmp / "data"), "--threads", "8", "--renderers", "2",
                             "--access-log", "-"],
                            stdout=subprocess.DEVNULL, stderr=log, env=env)
    deadline = time.monotonic() + 30
    while True:
        log.flush()
        text = (tmp / "server.log").read_text("utf-8", "replace")
        m = re.search(r"listening on http://[^:]+:(\d+)", text)
        if m:
            return proc, f"http://127.0.0.1:{m.group(1)}"
        if proc.poll() is not None or time.monotonic() > deadline:
            stop(proc)
            raise Failure("the server did not start:\n" + text)
        time.sleep(0.05)


def stop(proc):
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def chromium_command(chromium, tmp, name, url, *mode):
    return [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
            "--disable-background-networking", "--disable-component-update", "--disable-sync",
            f"--user-data-dir={tmp / ('profile-' + name)}", "--window-size=1280,900",
            "--virtual-time-budget=5000", *mode, url]


# ---- the page's URLs ---------------------------------------------------------------------------

class Elements(HTMLParser):
    """id -> attributes of every element with an id, and the src of every <img>."""

    def __init__(self):
        super().__init__()
        self.by_id, self.img_src, self.text_of, self._open = {}, [], {}, None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.by_id[a["id"]] = a
        if tag == "img" and a.get("src"):
            self.img_src.append(a["src"])
        self._open = a.get("id")

    def handle_data(self, data):
        if self._open:
            self.text_of[self._open] = self.text_of.get(self._open, "") + data

    def handle_endtag(self, tag):
        self._open = None


def page_urls(html):
    """The <img src> values and the script's frame list, as written in the page."""
    p = Elements()
    p.feed(html)
    m = re.search(r"var urls = (\[.*?\]);", html, re.S)
    check(m is not None, "the page has no frame list (var urls = [...])")
    return p.img_src, json.loads(m.group(1))


def check_urls(base, view_url, sim):
    """Every URL the page names resolves (against the page's URL) to one the API lists, answering 200."""
    status, ctype, body = http("GET", view_url)
    check(status == 200 and ctype.startswith("text/html"), f"GET {view_url}: {status} {ctype}")
    html = body.decode()
    img_src, frames = page_urls(html)
    want_frames = [base + u for u in sim["frames"]]
    got_frames = [urllib.parse.urljoin(view_url, u) for u in frames]
    check(got_frames == want_frames,
          f"the page's frame {frames[0]!r} resolves at {view_url} to {got_frames[0]}, "
          f"but the API lists {want_frames[0]} ({len(got_frames)} vs {len(want_frames)} frames)")
    for src in img_src:
        url = urllib.parse.urljoin(view_url, src)
        status, ctype, _ = http("GET", url)
        check(status == 200 and ctype.startswith("image/"),
              f"<img src={src!r}> resolves at {view_url} to {url}: {status} {ctype}")
    check(base + sim["plot_url"] in [urllib.parse.urljoin(view_url, s) for s in img_src],
          f"no <img> of the page resolves to the plot {sim['plot_url']} (srcs: {img_src})")
    for url in got_frames:
        status, ctype, _ = http("GET", url)
        check(status == 200 and ctype == "image/png", f"frame {url}: {status} {ctype}")
    return html


def check_dom(dom, view_url):
    """The DOM after the page's script ran: #frame and #plot load, #time shows the time."""
    p = Elements()
    p.feed(dom)
    for element in ("frame", "plot"):
        check(element in p.by_id and p.by_id[element].get("src"), f"the DOM has no #{element} with a src")
        url = urllib.parse.urljoin(view_url, p.by_id[element]["src"])
        status, ctype, _ = http("GET", url)
        check(status == 200 and ctype.startswith("image/"), f"#{element} src in the browser is {url}: {status} {ctype}")
    label = p.text_of.get("time", "").strip()
    check(re.fullmatch(r"t = -?\d+\.\d+ s", label) is not None, f"#time reads {label!r}, not 't = ... s'")


# ---- the screenshot ----------------------------------------------------------------------------

def check_screenshot(shot, frames, stroke_colours, width, height):
    """The frame box shows one of `frames` (decoded server PNGs); the plot's stroke colours are drawn."""
    import numpy as np
    background = frames[0][0, 0].astype(int)  # the renderer's flat background (corner pixel)
    is_bg = np.all(np.abs(shot.astype(int) - background) <= 2, axis=2)
    ys, xs = np.nonzero(is_bg)
    check(len(ys) > 0.25 * width * height,
          f"only {len(ys)} screenshot pixels have the frames' background colour {tuple(background)}: "
          "no frame is drawn (a broken image?)")
    y0, y1, x0, x1 = ys.min(), ys.max() + 1, xs.min(), xs.max() + 1
    check(abs((x1 - x0) - width) <= 3 and abs((y1 - y0) - height) <= 3,
          f"the frame's background spans {x1 - x0} x {y1 - y0} px at ({x0}, {y0}), not {width} x {height}")
    crop = shot[y0:y0 + height, x0:x0 + width].astype(int)
    check(crop.shape[:2] == (height, width), f"the frame box at ({x0}, {y0}) is cut off by the window")
    scores = [float(np.mean(np.all(np.abs(crop - f.astype(int)) <= 12, axis=2))) for f in frames]
    best = int(np.argmax(scores))
    check(scores[best] >= 0.97, f"the frame box matches no served frame: best is frame {best} with "
          f"{100 * scores[best]:.1f} % of pixels within 12 (need 97 %)")
    # The served frame itself is a drawing (robot and grid), not a flat box: pixels off the
    # background in many shades. That the drawing is the right robot is render/'s tests' job.
    f = frames[best].astype(int)
    drawn = ~np.all(np.abs(f - background) <= 24, axis=2)
    shades = len(np.unique(f[drawn].reshape(-1, 3), axis=0)) if drawn.any() else 0
    check(drawn.mean() > 0.01 and shades >= 200,
          f"frame {best} is nearly flat: {100 * drawn.mean():.1f} % pixels off the background, {shades} colours")
    # The plot: pixels of the SVG's stroke colours, outside the frame box.
    outside = np.ones(shot.shape[:2], dtype=bool)
    outside[y0:y1, x0:x1] = False
    counts = {}
    for colour in stroke_colours:
        near = np.all(np.abs(shot.astype(int) - np.array(colour)) <= 30, axis=2) & outside
        counts[colour] = int(near.sum())
    check(sum(n >= 100 for n in counts.values()) >= 3, f"the plot area holds too few stroke colours: pixels per colour {counts}")
    return best, scores[best], drawn.mean(), shades, counts


def stroke_colours(svg):
    hexes = sorted(set(re.findall(r'<polyline[^>]*stroke="#([0-9a-fA-F]{6})"', svg)))
    check(hexes, "the plot has no polylines")
    return [tuple(int(h[i:i + 2], 16) for i in (0, 2, 4)) for h in hexes]


# ---- the test ----------------------------------------------------------------------------------

def run(binary, chromium, tmp):
    proc, base = start_server(binary, tmp)
    runs = {}
    try:
        status, _, body = http("GET", base + "/robots/panda")
        check(status == 200, f"GET /robots/panda: {status} {body[:300]!r}")
        dof = json.loads(body)["dof"]
        q0 = ([0, -0.6, 0, -2.2, 0, 1.7, 0.8] + [0.02] * dof)[:dof]
        status, _, body = http("POST", base + "/simulate", {
            "robot": "panda", "q0": q0, "dt": 0.002, "duration": 1, "integrator": "rk4",
            "render": {"fps": 10, "width": 640, "height": 480}})
        check(status == 200, f"POST /simulate: {status} {body[:500]!r}")
        sim = json.loads(body)
        check(len(sim["frames"]) == 10, f"expected 10 frames, the API lists {len(sim['frames'])}")
        view_url = base + sim["view_url"]
        check(sim["view_url"] == f"/simulations/{sim['id']}/view", f"view_url is {sim['view_url']}")

        # the served frames and plot, fetched at the URLs the API lists (this renders them once)
        frames = []
        for u in sim["frames"]:
            status, _, png = http("GET", base + u)
            check(status == 200, f"GET {u}: {status}")
            frames.append(decode_png(png))
        status, _, svg = http("GET", base + sim["plot_url"])
        check(status == 200, f"GET {sim['plot_url']}: {status}")
        colours = stroke_colours(svg.decode())

        # chromium: the screenshot and the DOM, in parallel
        shot_path, dom_path = tmp / "shot.png", tmp / "dom.html"
        runs = {
            "screenshot": subprocess.Popen(chromium_command(chromium, tmp, "shot", view_url, f"--screenshot={shot_path}"),
                                           stdout=subprocess.DEVNULL, stderr=open(tmp / "chromium-shot.log", "wb")),
            "dump-dom": subprocess.Popen(chromium_command(chromium, tmp, "dom", view_url, "--dump-dom"),
                                         stdout=open(dom_path, "wb"), stderr=open(tmp / "chromium-dom.log", "wb")),
        }
        failures = []
        try:
            html = check_urls(base, view_url, sim)
            (tmp / "view.html").write_text(html)
            print(f"ok   urls: {len(sim['frames'])} frames and the plot resolve at {view_url} to the API's URLs, 200")
        except Failure as e:
            failures.append(f"urls: {e}")
        for name, p in runs.items():
            try:
                rc = p.wait(timeout=90)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
                rc = "timeout"
            check(rc == 0, f"chromium --{name} failed ({rc}), see {tmp}/chromium-*.log")
        try:
            check_dom(dom_path.read_text("utf-8", "replace"), view_url)
            print("ok   dom: #frame and #plot in the browser answer 200, #time shows the time")
        except Failure as e:
            failures.append(f"dom: {e}")
        try:
            check(shot_path.is_file(), "chromium wrote no screenshot")
            best, score, drawn, shades, counts = check_screenshot(decode_png(shot_path.read_bytes()), frames,
                                                                  colours, 640, 480)
            print(f"ok   screenshot: the frame box is frame {best} ({100 * score:.1f} % of pixels within 12; "
                  f"{100 * drawn:.1f} % drawn pixels, {shades} colours); plot stroke pixels {sorted(counts.values())}")
        except Failure as e:
            failures.append(f"screenshot: {e}")
        return failures
    finally:
        for p in runs.values():
            if p.poll() is None:
                p.kill()
                p.wait()
        stop(proc)


def main():
    binary = Path(sys.argv[1] if len(sys.argv) > 1 else
                  os.environ.get("CHAINDYN_SERVER", ROOT / "build" / "server" / "chaindyn-server"))
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if not chromium:
        print("SKIP: chromium is not installed (scripts/install-deps.sh installs it)")
        return SKIP
    try:
        import numpy  # noqa: F401
    except ImportError:
        print(f"FAIL: {sys.executable} has no numpy (python3-numpy, scripts/install-deps.sh)")
        return 1
    if not binary.is_file():
        print(f"FAIL: no server binary at {binary} (cmake --build build --target chaindyn-server)")
        return 1
    keep = os.environ.get("CHAINDYN_VIEW_KEEP")
    tmp = Path(tempfile.mkdtemp(prefix="chaindyn-view-"))
    started = time.monotonic()
    try:
        failures = run(binary, chromium, tmp)
    except Failure as e:
        failures = [str(e)]
    for f in failures:
        print("FAIL " + f)
    print(f"{'FAILED' if failures else 'PASSED'} in {time.monotonic() - started:.1f} s")
    for bulky in [*tmp.glob("profile-*"), tmp / "data"]:
        shutil.rmtree(bulky, ignore_errors=True)
    if keep:
        shutil.copytree(tmp, keep, dirs_exist_ok=True)
        print(f"kept the screenshot, DOM and logs in {keep}")
    if failures and not keep:
        print(f"the screenshot, DOM and logs are in {tmp}")
    else:
        shutil.rmtree(tmp, ignore_errors=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
