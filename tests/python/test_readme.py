"""The README's Python and command-line examples, executed as written.

The code blocks under "## Python" are extracted from README.md (as .ci/run extracts the test
command) and run in a scratch folder that sees the checkout's tests/ and clients/ folders;
the only change is the server URL: http://127.0.0.1:8080 becomes the test server's.
"""
import os
import re
import subprocess
import sys

import numpy as np

from conftest import ROOT

DEFAULT_URL = "http://127.0.0.1:8080"


def blocks(lang):
    text = (ROOT / "README.md").read_text()
    section = text.split("\n## Python", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```" + lang + r"\n(.*?)```", section, flags=re.S)


def scratch(tmp_path):
    for name in ("tests", "clients"):
        (tmp_path / name).symlink_to(ROOT / name)
    return tmp_path


def test_python_examples(server, tmp_path, monkeypatch):
    code = blocks("python")
    assert code, "README.md has no ```python blocks under ## Python"
    monkeypatch.chdir(scratch(tmp_path))
    ns = {}
    for block in code:
        exec(compile(block.replace(DEFAULT_URL, server.url), "README.md", "exec"), ns)
    np.testing.assert_allclose(ns["tau"], [74.69616155, -33.06766016, -3.23057314], atol=5e-8)
    assert ns["M"].shape == (1000, 6, 6)
    assert ns["sim"].ok and len(list((tmp_path / "out").glob("frame_*.png"))) == len(ns["sim"].frame_urls) > 0
    assert ns["png"][:4] == b"\x89PNG"
    ns["c"].delete_robot("gen3")


def test_command_line_examples(server, tmp_path):
    code = blocks("sh")
    assert code, "README.md has no ```sh block under ## Python"
    env = {**os.environ, "CHAINDYN_URL": server.url,
           "PATH": os.path.dirname(sys.executable) + os.pathsep + os.environ["PATH"]}
    for block in code:
        p = subprocess.run(["bash", "-euo", "pipefail", "-c", block], cwd=scratch(tmp_path), env=env,
                           capture_output=True, text=True, timeout=180)
        assert p.returncode == 0, p.stdout + p.stderr
    assert "uploaded kinova_gen3: 7 joints" in p.stdout
    assert len(list((tmp_path / "out").glob("frame_*.png"))) > 0
