"""pip install of clients/python works offline (Debian's setuptools, no build isolation)."""
import os
import shutil
import subprocess
import sys

from conftest import ROOT


def test_pip_install_offline(tmp_path):
    # A copy: setuptools builds in the source tree (build/, *.egg-info).
    src = tmp_path / "src"
    shutil.copytree(ROOT / "clients" / "python", src, ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
    target = tmp_path / "site"
    # --target: the same build and install as into a venv, without creating one (ensurepip is slow).
    p = subprocess.run([sys.executable, "-m", "pip", "install", "--no-index", "--no-build-isolation", "--no-deps",
                        "--target", str(target), str(src)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    env = {**os.environ, "PYTHONPATH": str(target)}
    out = subprocess.run([sys.executable, "-c", "import chaindyn; print(chaindyn.__file__)"], cwd=tmp_path, env=env,
                         capture_output=True, text=True, check=True).stdout
    assert out.startswith(str(target))
    h = subprocess.run([sys.executable, str(target / "bin" / "chaindyn"), "--help"], env=env,
                       capture_output=True, text=True, check=True).stdout
    assert "upload" in h and "simulate" in h
