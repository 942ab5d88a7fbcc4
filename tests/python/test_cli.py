"""python3 -m chaindyn upload / simulate / robots, end to end against a real server."""
import json
import os
import subprocess
import sys

from conftest import ROOT
from test_client import png_size
from test_upload import GEN3, KORTEX


def run(server, *args, cwd=None, expect=0):
    env = {**os.environ, "PYTHONPATH": str(ROOT / "clients" / "python")}
    env.pop("CHAINDYN_URL", None)
    p = subprocess.run([sys.executable, "-m", "chaindyn", *args, "--url", server.url], cwd=cwd, env=env,
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == expect, p.stdout + p.stderr
    return p


def test_cli_upload_simulate_frames(server, tmp_path, client):
    p = run(server, "upload", "gen3_cli", str(GEN3), "--package-dir", str(KORTEX))
    assert "uploaded gen3_cli: 7 joints" in p.stdout and "8 meshes" in p.stdout
    req = tmp_path / "request.json"
    req.write_text(json.dumps({"robot": "gen3_cli", "q0": [0, 0.26, 3.14, -2.27, 0, 0.96, 1.57], "dt": 0.002,
                               "duration": 0.2, "integrator": "rk4",
                               "render": {"fps": 20, "width": 120, "height": 90}}))
    p = run(server, "simulate", str(req), "--frames", str(tmp_path / "out"), "-o", str(tmp_path / "sim.json"))
    assert "101 records" in p.stdout and "4 frames" in p.stdout and "/view" in p.stdout
    frames = sorted((tmp_path / "out").glob("*.png"))
    assert len(frames) == 4 and all(png_size(f.read_bytes()) == (120, 90) for f in frames)
    doc = json.loads((tmp_path / "sim.json").read_text())
    assert doc["robot"] == "gen3_cli" and len(doc["q"]) == 101
    assert "gen3_cli" in run(server, "robots").stdout
    client.delete_robot("gen3_cli")


def test_cli_problem_is_reported(server, tmp_path):
    req = tmp_path / "bad.json"
    req.write_text(json.dumps({"robot": "mr_example", "q0": [0, 0], "dt": 0.01, "steps": 3}))
    p = run(server, "simulate", str(req), expect=1)
    assert "400" in p.stderr and "/q0" in p.stderr
    p = run(server, "upload", "x", str(tmp_path / "missing.urdf"), expect=2)
    assert "missing.urdf" in p.stderr


def test_cli_exit_status_of_failed_and_warned_runs(server, tmp_path):
    # 3: the run stopped early (the Panda at dt 0.1 without stops diverges).
    req = tmp_path / "diverges.json"
    req.write_text(json.dumps({"robot": "panda", "q0": [0, -0.3, 0, -2.0, 0, 1.8, 0.8, 0.02, 0.02], "dt": 0.1,
                               "steps": 30, "joint_limits": "ignore"}))
    p = run(server, "simulate", str(req), expect=3)
    assert "failed (diverged)" in p.stdout and '"kind": "diverged"' in p.stderr
    # 4: to the end, with a warning about the run (explicit Euler at a coarse dt drifts).
    req = tmp_path / "drifts.json"
    req.write_text(json.dumps({"robot": "mr_example", "q0": [0.3, -0.2, 0.5], "dt": 0.02, "steps": 100,
                               "joint_friction": False}))
    p = run(server, "simulate", str(req), expect=4)
    assert ", ok" in p.stdout and "energy_drift" in p.stderr
