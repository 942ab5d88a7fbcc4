"""chaindyn.Client against a real server: every query route, batches, the book's numbers."""
import struct

import numpy as np
import pytest

import chaindyn

# Modern Robotics, the InverseDynamics worked example (the README's curl request).
MR = dict(q=[0.1, 0.1, 0.1], qd=[0.1, 0.2, 0.3], qdd=[2, 1.5, 1], gravity=[0, 0, -9.8], f_tip=[1, 1, 1, 1, 1, 1])
MR_TAU = np.array([74.69616155, -33.06766016, -3.23057314])

rng = np.random.default_rng(16)


def states(n, k):
    return rng.uniform(-1.5, 1.5, size=(k, n))


def test_inverse_dynamics_book_example(any_client):
    tau = any_client.inverse_dynamics("mr_example", **MR)
    assert tau.shape == (3,)
    np.testing.assert_allclose(tau, MR_TAU, rtol=0, atol=5e-8)


def test_inverse_dynamics_batch_equals_single_calls(any_client):
    Q, QD, QDD = states(6, 5), states(6, 5), states(6, 5)
    F = rng.normal(size=(5, 6))
    tau = any_client.inverse_dynamics("ur5", Q, QD, QDD, f_tip=F)
    assert tau.shape == (5, 6)
    for k in range(5):
        single = any_client.inverse_dynamics("ur5", Q[k], QD[k], QDD[k], f_tip=F[k])
        # the server's vectorised batch equals single states to 1e-13 (its SIMD sin/cos differ by ulps)
        assert np.allclose(tau[k], single, rtol=1e-13, atol=1e-13 * np.abs(single).max())
    # A 1-D argument is used for every row of a batch.
    same_qd = any_client.inverse_dynamics("ur5", Q, QD[0], QDD)
    single = any_client.inverse_dynamics("ur5", Q[2], QD[0], QDD[2])
    assert np.allclose(same_qd[2], single, rtol=1e-13, atol=1e-13 * np.abs(single).max())


def test_explain_terms_sum_to_tau(client):
    tau, links = client.inverse_dynamics("mr_example", **MR, explain=True)
    np.testing.assert_allclose(tau, MR_TAU, atol=5e-8)
    assert len(links) == 3
    for i, l in enumerate(links):
        assert l["tau"] == pytest.approx(tau[i], rel=1e-12, abs=1e-12)
        np.testing.assert_allclose(l["rigid_body"], l["inertial"] + l["gyroscopic"], rtol=1e-9, atol=1e-9)


def test_mass_matrix_columns_are_inverse_dynamics(client):
    q = states(7, 1)[0]
    M = client.mass_matrix("panda", q[:7].tolist() + [0.01, 0.02])
    n = M.shape[0]
    assert M.shape == (9, 9)
    np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(M) > 0)
    qfull = q[:7].tolist() + [0.01, 0.02]
    cols = client.inverse_dynamics("panda", qfull, np.zeros(n), np.eye(n), gravity=[0, 0, 0])
    np.testing.assert_allclose(cols.T, M, rtol=1e-9, atol=1e-12)
    # a batch runs the vectorised CRBA: equal to the single query's to 1e-13 of its largest
    # entry (docs/api.md), not bit for bit
    Ms = client.mass_matrix("panda", np.array([qfull, qfull]))
    assert Ms.shape == (2, 9, 9)
    np.testing.assert_allclose(Ms[0], M, rtol=0, atol=1e-13 * np.abs(M).max())
    assert np.array_equal(Ms[0], Ms[1])


def test_forward_dynamics_inverts_inverse_dynamics(any_client):
    Q, QD, QDD = states(6, 4), states(6, 4), states(6, 4)
    tau = any_client.inverse_dynamics("ur5", Q, QD, QDD)
    qdd = any_client.forward_dynamics("ur5", Q, QD, tau)
    np.testing.assert_allclose(qdd, QDD, rtol=1e-9, atol=1e-9)
    # a batch runs the vectorised ABA: equal to the single query's to the ABA's own rounding,
    # up to ~1e-12 of max(1, |qdd|) on the UR5 (docs/api.md), not bit for bit
    one = any_client.forward_dynamics("ur5", Q[1], QD[1], tau[1])
    np.testing.assert_allclose(one, qdd[1], rtol=0, atol=2e-12 * max(1.0, np.abs(one).max()))


def test_bias_forces_sum_to_inverse_dynamics(client):
    q, qd, qdd = states(3, 3)
    f = [1, -2, 0.5, 3, 1, -1]
    b = client.bias_forces("mr_example", q, qd, f_tip=f, gravity=[0, 0, -9.8])
    M = client.mass_matrix("mr_example", q)
    tau = client.inverse_dynamics("mr_example", q, qd, qdd, f_tip=f, gravity=[0, 0, -9.8])
    np.testing.assert_allclose(M @ qdd + b.c + b.g + b.jt_f, tau, rtol=1e-9, atol=1e-9)
    B = client.bias_forces("mr_example", np.array([q, qd]), qd, f_tip=f, gravity=[0, 0, -9.8])
    assert B.c.shape == (2, 3) and np.array_equal(B.g[0], b.g)


def hat(w):
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def test_jacobian_against_finite_differences_of_fk(any_client):
    q, qd = states(6, 2)
    T = any_client.forward_kinematics("ur5", q)
    assert T.shape == (4, 4)
    np.testing.assert_allclose(T[3], [0, 0, 0, 1], atol=0)
    np.testing.assert_allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-12)
    h = 1e-6
    Tp, Tm = any_client.forward_kinematics("ur5", np.array([q + h * qd, q - h * qd]))
    Tdot = (Tp - Tm) / (2 * h)
    Vs = Tdot @ np.linalg.inv(T)  # [V_s] = Tdot T^-1 (book 3.70)
    Js = any_client.jacobian("ur5", q)
    assert Js.shape == (6, 6)
    w, v = (Js @ qd)[:3], (Js @ qd)[3:]
    np.testing.assert_allclose(Vs[:3, :3], hat(w), atol=1e-7)
    np.testing.assert_allclose(Vs[:3, 3], v, atol=1e-7)
    Jb = any_client.jacobian("ur5", q, kind="body")
    Vb = np.linalg.inv(T) @ Tdot
    np.testing.assert_allclose(Vb[:3, 3], (Jb @ qd)[3:], atol=1e-7)
    both = any_client.jacobian("ur5", np.array([q, qd]))
    assert both.shape == (2, 6, 6) and np.array_equal(both[0], Js)


def test_inverse_kinematics_reaches_fk_targets(client):
    qs = rng.uniform(-1, 1, size=(3, 6))
    Ts = client.forward_kinematics("ur5", qs)
    r = client.inverse_kinematics("ur5", Ts[0], q0=qs[0] + 0.05)
    assert r.success and r.iterations >= 1
    np.testing.assert_allclose(client.forward_kinematics("ur5", r.q), Ts[0], atol=1e-5)
    rb = client.inverse_kinematics("ur5", Ts, q0=qs + 0.05)
    assert rb.q.shape == (3, 6) and rb.success.all()
    np.testing.assert_allclose(client.forward_kinematics("ur5", rb.q), Ts, atol=1e-5)
    assert r.reason == "" and rb.reason == ["", "", ""]
    q, success, iterations, error_omega, error_v, frame = r  # still a 6-tuple
    # A target 10 m away is out of the UR5's reach: no success, and the reason says so.
    far = np.array(Ts[0])
    far[:3, 3] = [10.0, 0.0, 0.0]
    miss = client.inverse_kinematics("ur5", far, q0=qs[0], max_iterations=20)
    assert not miss.success and "out of reach" in miss.reason


def test_trajectory_and_time_optimal(client):
    # the book's CubicTimeScaling(2, 0.6) = 0.216 and its joint path
    r = client.trajectory("joint", [0, 1], [1, 3], 2, scaling="cubic", dt=0.6)
    assert r["t"][-1] == 2 and abs(r["s"][1] - 0.216) < 1e-15
    np.testing.assert_allclose(r["q"][1], [0.216, 1.432], atol=1e-15)
    # the minimum-time scaling of a UR5 spline: the torques of its samples, recomputed, stay inside
    # the URDF effort limits (150 / 28 N m), and some joint is at its limit
    wp = [[0, -1, 1, 0, 0.5, 0], [0.8, -1.4, 1.6, 0.4, 0.2, 0.3], [1.2, -1.1, 0.9, 0.6, 0.8, 0]]
    a = client.time_optimal("ur5", waypoints=wp, grid=200)
    assert a["duration"] > 0 and a["t"][-1] == a["duration"] and a["tau"].shape == (200, 6)
    tau = client.inverse_dynamics("ur5", a["q"], a["qd"], a["qdd"])
    limit = np.array([150, 150, 150, 28, 28, 28])
    assert (np.abs(tau) <= limit * 1.005).all()
    assert (np.abs(tau) / limit).max(axis=1).mean() > 0.95
    with pytest.raises(chaindyn.ProblemError) as e:
        client.time_optimal("ur5", waypoints=wp, grid=2)
    assert e.value.status == 400


def png_size(png):
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", png[16:24])


def test_render_png(client):
    png = client.render("ur5", [0, -1, 1, 0, 0.5, 0], width=160, height=120)
    assert png_size(png) == (160, 120)


def test_problem_error_fields(any_client):
    with pytest.raises(chaindyn.ProblemError) as e:
        any_client.inverse_dynamics("ur5", [0, 0, 0], [0] * 6, [0] * 6)
    p = e.value
    assert p.status == 400 and p.pointer == "/q" and p.title
    assert "6" in p.detail and p.problem["status"] == 400 and p.type.endswith("invalid-request")
    with pytest.raises(chaindyn.ProblemError) as e:
        any_client.mass_matrix("no_such_robot", [0])
    assert e.value.status == 404 and e.value.pointer == "/robot"
    with pytest.raises(chaindyn.ProblemError) as e:
        any_client.inverse_kinematics("ur5", np.array([np.eye(4), 2 * np.eye(4)]))  # not a rigid transform
    assert e.value.status == 400 and e.value.pointer == "/states/1/target/3"
    with pytest.raises(ValueError):  # caught here: 2 states of q, 3 of qd
        any_client.inverse_dynamics("ur5", np.zeros((2, 6)), np.zeros((3, 6)), np.zeros(6))


def test_method_choice(client):
    """The book's methods (n inverse-dynamics calls; n + 1 calls and Cholesky): the same M and qdd
    as the defaults."""
    q, qd, tau = states(6, 3)
    M = client.mass_matrix("ur5", q, method="newton_euler")
    np.testing.assert_allclose(M, client.mass_matrix("ur5", q), rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(client.forward_dynamics("ur5", q, qd, tau, method="newton_euler"),
                               client.forward_dynamics("ur5", q, qd, tau), rtol=1e-10, atol=1e-10)


def test_robots_and_description(client):
    names = {r["name"] for r in client.robots()}
    assert {"mr_example", "ur5", "panda"} <= names
    d = client.robot("ur5")
    assert d["dof"] == 6 and len(d["joints"]) == 6
    assert "<robot" in client.robot_urdf("ur5")
    with pytest.raises(chaindyn.ProblemError) as e:
        client.robot("nope")
    assert e.value.status == 404


def test_connection_survives_server_idle_close(tmp_path):
    """The server closes an idle keep-alive connection: the next call reconnects and succeeds."""
    import time
    from conftest import Server
    s = Server(tmp_path, "--keep-alive-timeout", "1")
    try:
        c = chaindyn.Client(s.url)
        assert c.healthz()["status"] == "ok"
        time.sleep(1.6)
        np.testing.assert_allclose(c.inverse_dynamics("mr_example", **MR), MR_TAU, atol=5e-8)
        c.close()
    finally:
        s.stop()


def test_api_key(tmp_path):
    from conftest import Server
    s = Server(tmp_path, "--api-key", "s3cret-key")
    try:
        with chaindyn.Client(s.url, api_key="s3cret-key") as c:
            np.testing.assert_allclose(c.inverse_dynamics("mr_example", **MR), MR_TAU, atol=5e-8)
        with chaindyn.Client(s.url) as c, pytest.raises(chaindyn.ProblemError) as e:
            c.robots()
        assert e.value.status == 401
        with chaindyn.Client(s.url, api_key="wrong") as c, pytest.raises(chaindyn.ProblemError) as e:
            c.robots()
        assert e.value.status == 401
    finally:
        s.stop()


def test_every_route_has_a_method(client):
    ops = {f"{m.upper()} {p}" for p, item in client.openapi()["paths"].items() for m in item
           if m in ("get", "post", "put", "delete", "patch")}
    from chaindyn.client import ROUTES
    assert ops, "the server's openapi lists no operations"
    missing = sorted(ops - ROUTES.keys())
    assert not missing, f"routes of the server without a client method: {missing}"
    for op, name in ROUTES.items():
        if name:
            owner, _, attr = name.rpartition(".")
            assert hasattr(chaindyn.Simulation if owner else chaindyn.Client, attr) or attr == "view_url", op
