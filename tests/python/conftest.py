"""A real chaindyn-server for the tests: from the build tree, on a free port, data in a temp dir.

The binary: $CHAINDYN_SERVER, else $CHAINDYN_BUILD_DIR/server/chaindyn-server, else
build/server/chaindyn-server of this checkout. `robots`: the robots folder (default the bundled
robots/).
"""
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "clients" / "python"))

import chaindyn  # noqa: E402


def server_binary():
    if os.environ.get("CHAINDYN_SERVER"):
        return Path(os.environ["CHAINDYN_SERVER"])
    build = Path(os.environ.get("CHAINDYN_BUILD_DIR", ROOT / "build"))
    return build / "server" / "chaindyn-server"


class Server:
    def __init__(self, tmp, *extra, robots=None):
        binary = server_binary()
        if not binary.is_file():
            pytest.fail(f"no server binary at {binary}: build it (cmake --build build --target chaindyn-server) "
                        "or set CHAINDYN_SERVER / CHAINDYN_BUILD_DIR")
        self.data = Path(tmp) / "data"
        self.log = open(Path(tmp) / "server.log", "w+b")
        env = {k: v for k, v in os.environ.items() if not k.startswith("CHAINDYN_")}
        self.proc = subprocess.Popen(
            [str(binary), "--port", "0", "--host", "127.0.0.1", "--robots", str(robots or ROOT / "robots"),
             "--data", str(self.data), "--threads", "8", "--renderers", "2", "--access-log", "off", *extra],
            stdout=subprocess.DEVNULL, stderr=self.log, env=env)
        deadline = time.monotonic() + 30
        port = None
        while port is None:
            if self.proc.poll() is not None or time.monotonic() > deadline:
                self.stop()
                pytest.fail("the server did not start:\n" + self.text())
            m = re.search(r"listening on http://[^:]+:(\d+)", self.text())
            if m:
                port = int(m.group(1))
            else:
                time.sleep(0.05)
        self.url = f"http://127.0.0.1:{port}"

    def text(self):
        self.log.flush()
        self.log.seek(0)
        return self.log.read().decode("utf-8", "replace")

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.log.close()


@pytest.fixture(scope="session")
def server(tmp_path_factory):
    s = Server(tmp_path_factory.mktemp("server"))
    yield s
    s.stop()


@pytest.fixture
def client(server):
    c = chaindyn.Client(server.url, timeout=60)
    yield c
    c.close()


@pytest.fixture(params=["json", "cbor"])
def any_client(server, request):
    if request.param == "cbor" and not chaindyn.HAVE_CBOR:
        pytest.skip("cbor2 is not installed (Debian: python3-cbor2)")
    c = chaindyn.Client(server.url, format=request.param)
    yield c
    c.close()
