"""Renderer processes through the real server: by default the frames are drawn by chaindyn-renderer
children (one per core); they are byte for byte the frames a server drawing in process
(--render-processes 0) sends; a child killed between frames is replaced without a failed request.
"""
import os
import signal
import time

import chaindyn

from conftest import Server


def children(pid):
    """The server's child processes as {pid: executable name}."""
    out = {}
    for tid in os.listdir(f"/proc/{pid}/task"):
        with open(f"/proc/{pid}/task/{tid}/children") as f:
            for c in f.read().split():
                try:
                    out[int(c)] = os.path.basename(os.readlink(f"/proc/{c}/exe"))
                except OSError:
                    pass  # gone meanwhile
    return out


def renderers(pid):
    return sorted(c for c, exe in children(pid).items() if exe == "chaindyn-renderer")


def frames_of(url, k_range):
    c = chaindyn.Client(url, timeout=60)
    try:
        sim = c.simulate("panda", [0, -0.5, 0, -2, 0, 1.6, 0.8, 0.02, 0.02], dt=0.01, duration=1,
                         render={"fps": 10, "width": 160, "height": 120})
        return [sim.frame(k) for k in k_range]
    finally:
        c.close()


def available_cores():
    """As the server counts them: CPUs, at most the affinity mask's and the cgroup v2 quota."""
    n = min(os.cpu_count() or 1, len(os.sched_getaffinity(0)))
    try:
        quota, period = open("/sys/fs/cgroup/cpu.max").read().split()
        if quota != "max" and int(period) > 0:
            n = min(n, max(1, -(-int(quota) // int(period))))
    except (OSError, ValueError):
        pass
    return n


def test_frames_from_renderer_processes_equal_frames_drawn_in_process(tmp_path):
    cores = available_cores()
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    default = Server(tmp_path / "a")
    in_process = Server(tmp_path / "b", "--render-processes", "0")
    try:
        assert len(renderers(default.proc.pid)) == cores  # started and warmed before listening
        assert renderers(in_process.proc.pid) == []
        a = frames_of(default.url, range(4))
        b = frames_of(in_process.url, range(4))
        assert all(f.startswith(b"\x89PNG") for f in a)
        assert a == b
    finally:
        default.stop()
        in_process.stop()


def test_a_killed_renderer_process_is_replaced_and_no_frame_fails(tmp_path):
    s = Server(tmp_path, "--render-processes", "1", "--frame-readahead", "0")
    try:
        [before] = renderers(s.proc.pid)
        c = chaindyn.Client(s.url, timeout=60)
        sim = c.simulate("panda", [0, -0.5, 0, -2, 0, 1.6, 0.8, 0.02, 0.02], dt=0.01, duration=1,
                         render={"fps": 10, "width": 160, "height": 120})
        first = sim.frame(0)
        os.kill(before, signal.SIGKILL)
        deadline = time.monotonic() + 10
        while before in renderers(s.proc.pid) and time.monotonic() < deadline:
            time.sleep(0.01)  # dead: a zombie (no /proc/PID/exe) until the server's next picture
        assert sim.frame(1).startswith(b"\x89PNG")  # drawn by a new child
        [after] = renderers(s.proc.pid)
        assert after != before
        assert sim.frame(0) == first  # cached, or drawn again the same
        c.close()
        assert s.proc.poll() is None
    finally:
        s.stop()


def test_a_server_whose_renderer_processes_cannot_draw_draws_in_process(tmp_path):
    """A broken chaindyn-renderer (here one that exits at once) fails the warm-up: the server says
    so, starts all the same and draws in its own process."""
    import subprocess
    from conftest import server_binary, ROOT
    env = {k: v for k, v in os.environ.items() if not k.startswith("CHAINDYN_")}
    env["CHAINDYN_RENDERER"] = "/bin/true"
    log = open(tmp_path / "server.log", "w+b")
    proc = subprocess.Popen([str(server_binary()), "--port", "0", "--robots", str(ROOT / "robots"),
                             "--data", str(tmp_path / "data"), "--access-log", "off"],
                            stdout=subprocess.DEVNULL, stderr=log, env=env)
    try:
        deadline = time.monotonic() + 30
        text = ""
        while "listening on" not in text:
            assert proc.poll() is None and time.monotonic() < deadline, text
            time.sleep(0.05)
            log.seek(0)
            text = log.read().decode()
        assert "renderer processes failed" in text and "drawn in this process" in text
        port = int(text.split("listening on http://127.0.0.1:")[1].split()[0])
        assert renderers(proc.pid) == []
        c = chaindyn.Client(f"http://127.0.0.1:{port}", timeout=60)
        png = c.request("POST", "/render", {"robot": "planar_2r", "q": [0.1, 0.2], "width": 64, "height": 48},
                        accept="image/png").body
        c.close()
        assert png.startswith(b"\x89PNG")
    finally:
        proc.terminate()
        proc.wait(timeout=15)
        log.close()
