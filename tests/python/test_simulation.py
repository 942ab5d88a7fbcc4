"""Client.simulate and Simulation against a real server."""
import numpy as np
import pytest

import chaindyn

from test_client import png_size


def test_passive_rk4_conserves_energy(any_client):
    sim = any_client.simulate("mr_example", [0.3, -0.2, 0.5], dt=0.001, steps=500, integrator="rk4",
                              gravity=[0, 0, -9.8], joint_friction=False)
    assert isinstance(sim, chaindyn.Simulation) and sim.ok and sim.id
    K = len(sim.t)
    assert K == 501 and sim.q.shape == (K, 3) and sim.qd.shape == (K, 3)
    assert sim.qdd.shape == (K, 3) and sim.tau.shape == (K, 3) and sim.energy.shape == (K,)
    np.testing.assert_allclose(sim.q[0], [0.3, -0.2, 0.5], atol=0)
    np.testing.assert_allclose(sim.t[-1], 0.5, rtol=1e-12)
    # No torque, no friction: kinetic + potential energy stays put (RK4, dt = 1 ms).
    assert np.ptp(sim.energy) < 1e-6 * max(1.0, abs(sim.energy[0]))
    assert np.all(sim.tau == 0)
    assert isinstance(sim.warnings, list) and isinstance(sim.events, list)
    # qdd[k] is the forward dynamics at the recorded state.
    k = 200
    qdd = any_client.forward_dynamics("mr_example", sim.q[k], sim.qd[k], sim.tau[k], gravity=[0, 0, -9.8])
    np.testing.assert_allclose(sim.qdd[k], qdd, rtol=1e-9, atol=1e-9)
    again = any_client.simulation(sim.id)
    assert np.array_equal(again.q, sim.q) and np.array_equal(again.energy, sim.energy)


def test_constant_torque_array_and_frames(client, tmp_path):
    sim = client.simulate("planar_2r", [0.1, 0.2], dt=0.01, duration=0.2, torques=np.array([0.5, -0.1]),
                          render={"fps": 20, "width": 96, "height": 72})
    assert sim.ok and np.allclose(sim.tau, [0.5, -0.1])
    assert len(sim.frame_urls) == 4
    assert png_size(sim.frame(1)) == (96, 72)
    paths = sim.save_frames(tmp_path / "frames")
    assert [p.name for p in paths] == [f"frame_{k:05d}.png" for k in range(4)]
    assert all(png_size(p.read_bytes()) == (96, 72) for p in paths)
    svg = sim.plot_svg()
    assert "<svg" in svg and "</svg>" in svg
    assert sim.view_url.startswith(client.url + "/simulations/" + sim.id)
    page = client.request("GET", sim.view_url[len(client.url):], accept="text/html").body
    assert b"<html" in page.lower()


def test_frames_without_render_request(client, tmp_path):
    sim = client.simulate("planar_2r", [0.1, 0.2], dt=0.01, steps=5)
    assert sim.frame_urls == []
    paths = sim.save_frames(tmp_path)  # every frame the server has for it, until its 404
    assert len(paths) >= 1 and png_size(paths[0].read_bytes())[0] > 0


def test_simulate_problem(client):
    with pytest.raises(chaindyn.ProblemError) as e:
        client.simulate("mr_example", [0, 0, 0], dt=-1, steps=3)
    assert e.value.status == 400 and e.value.pointer == "/dt"
    with pytest.raises(chaindyn.ProblemError) as e:
        client.simulation("0123456789abcdef")
    assert e.value.status == 404


def test_async_job(client):
    """Jobs: 202 + Location, status/progress, wait, cancel (DELETE) then 404."""
    sim = client.simulate("panda", [0, -0.5, 0, -2, 0, 1.6, 0.8, 0.02, 0.02], dt=0.001, steps=20000,
                          integrator="rk4", wait=False)
    assert sim.asynchronous
    assert sim.status() in ("queued", "running", "done")
    assert 0.0 <= sim.progress <= 1.0
    sim.wait(timeout=120)
    assert sim.status() == "done" and sim.progress == 1.0 and len(sim.t) == 20001
    job = client.simulate("panda", [0, -0.5, 0, -2, 0, 1.6, 0.8, 0.02, 0.02], dt=0.0001, steps=400000,
                          integrator="rk4", wait=False)
    job.cancel()
    with pytest.raises(chaindyn.ProblemError) as e:
        job.status()
    assert e.value.status == 404


def test_simulation_list_and_delete(client):
    sim = client.simulate("planar_2r", [0.1, 0.2], dt=0.01, steps=3)
    listed = client.simulations(limit=50)
    assert sim.id in [s["id"] for s in listed]
    client.delete_simulation(sim.id)
    with pytest.raises(chaindyn.ProblemError) as e:
        client.simulation(sim.id)
    assert e.value.status == 404


def test_fields_selects_arrays(client):
    sim = client.simulate("planar_2r", [0.1, 0.2], dt=0.01, steps=4)
    part = client.simulation(sim.id, fields=["t", "q"])
    assert np.array_equal(part.t, sim.t) and np.array_equal(part.q, sim.q)
    assert part.qd is None
    assert part.tau is None and part.energy is None


def _get(server, path):
    import json
    import urllib.request
    with urllib.request.urlopen(server.url + path, timeout=60) as r:
        return json.loads(r.read())


def _post(server, path, body):
    import json
    import urllib.request
    req = urllib.request.Request(server.url + path, data=json.dumps(body).encode(),
                                 headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=120) as r:
        return json.loads(r.read())


def test_divergence_is_named_and_listed_as_failed(server):
    # The Panda at dt 0.1 without its stops: the fingers fly off. A divergence, not a "singular"
    # mass matrix (the finger is light against the arm's inertia about the base, not against its
    # own subtree's about its axis).
    s = _post(server, "/simulate", {"robot": "panda", "q0": [0, -0.3, 0, -2.0, 0, 1.8, 0.8, 0.02, 0.02],
                                    "dt": 0.1, "steps": 30, "joint_limits": "ignore"})
    assert s["ok"] is False and s["status"] == "failed" and s["reason"] == "diverged", s.get("message")
    assert 0 < s["failed_step"] < 30
    assert "singular" not in s["message"]
    assert "fastest joint" in s["failed_quantity"] and "smaller dt" in s["advice"]
    assert "joint_limits \"enforce\"" in s["advice"] and "semi_implicit_euler" in s["advice"]  # euler, ignore
    assert any(w["kind"] == "diverged" for w in s["warnings"])
    # The listing and ?fields= tell the failure without the arrays.
    listed = [e for e in _get(server, "/simulations?limit=1000")["simulations"] if e["id"] == s["id"]]
    assert listed and listed[0]["status"] == "failed" and listed[0]["reason"] == "diverged"
    assert listed[0]["progress"] == s["failed_step"] / 30
    f = _get(server, f"/simulations/{s['id']}?fields=t")
    assert f["ok"] is False and f["reason"] == "diverged" and f["status"] == "failed"
    assert f["warnings"] == s["warnings"] and f["events_total"] == s["events_total"]
    assert "events" not in f and "q" not in f and len(f["t"]) == len(s["t"])
    g = _get(server, f"/simulations/{s['id']}?fields=events")
    assert g["events"] == s["events"]
    # The plot and the view page say it failed, where, and list the warnings.
    import urllib.request
    for page in ("plot.svg", "view"):
        with urllib.request.urlopen(f"{server.url}/simulations/{s['id']}/{page}", timeout=60) as r:
            text = r.read().decode()
        assert f"failed (diverged) at step {s['failed_step']}" in text, page
    # A run that went to the end: ok, reason null.
    ok = _post(server, "/simulate", {"robot": "panda", "q0": [0, -0.3, 0, -2.0, 0, 1.8, 0.8, 0.02, 0.02],
                                     "dt": 0.001, "steps": 10})
    assert ok["ok"] is True and ok["reason"] is None and ok["status"] == "done"
    assert _get(server, f"/simulations/{ok['id']}?fields=q")["reason"] is None


def test_drift_advice_fits_the_run(server):
    # The advice of energy_drift never names the integrator the run already uses.
    drifted = 0
    for integrator in ("euler", "semi_implicit_euler", "rk4"):
        s = _post(server, "/simulate", {"robot": "mr_example", "q0": [0.3, -0.2, 0.5], "dt": 0.05, "steps": 200,
                                        "integrator": integrator, "joint_friction": False})
        drift = [w["detail"] for w in s["warnings"] if w["kind"] == "energy_drift"]
        if integrator == "euler":
            assert drift, s["warnings"]  # explicit Euler at 50 ms drifts
        for d in drift:
            drifted += 1
            advice = d.split("; try ", 1)[1]
            assert "a smaller dt (e.g. 0.005 s)" in advice
            assert f'"{integrator}"' not in advice, advice
            if integrator == "rk4":
                assert "integrator" not in advice, advice
    assert drifted >= 1
