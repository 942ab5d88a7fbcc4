"""chaindyn.Client: one method per route of the chaindyn HTTP API, numpy in and out."""
from __future__ import annotations

from collections import namedtuple
from pathlib import Path

import numpy as np

from . import packages
from ._http import ProblemError, Transport, multipart
from .simulation import Simulation

BiasForces = namedtuple("BiasForces", "c g jt_f")
BiasForces.__doc__ = "c(q, qd), g(q) and J^T(q) F_tip, so that tau = M qdd + c + g + jt_f."
class IKResult(namedtuple("IKResult", "q success iterations error_omega error_v frame")):
    """Newton-Raphson IK answer; for a batch every field but frame is an array.

    The attribute reason (not a tuple field, so six-way unpacking keeps working) says why
    success is false: the pose error left, or the joints outside their limits ("" on success;
    for a batch a list of one string per target).
    """

    def __new__(cls, q, success, iterations, error_omega, error_v, frame, reason=""):
        self = super().__new__(cls, q, success, iterations, error_omega, error_v, frame)
        self.reason = reason
        return self


def _vec(x, name):
    a = np.asarray(x, dtype=float)
    if a.ndim not in (1, 2):
        raise ValueError(f"{name} must be a vector (one state) or a 2-D array (one state per row)")
    return a


def _robot(robot):
    """A robot name, or an inline URDF {"urdf": text} (a str starting with '<' is taken as URDF)."""
    if isinstance(robot, dict):
        return robot
    if isinstance(robot, str) and robot.lstrip().startswith("<"):
        return {"urdf": robot}
    return str(robot)


def _drop_none(d):
    return {k: v for k, v in d.items() if v is not None}


def _list(x):
    return None if x is None else np.asarray(x, dtype=float).tolist()


class Client:
    """A client of one chaindyn server.

    >>> c = Client("http://127.0.0.1:8080")
    >>> c.inverse_dynamics("mr_example", q, qd, qdd)       # one state -> tau, shape (n,)
    >>> c.inverse_dynamics("mr_example", Q, QD, QDD)       # N states (rows) -> tau, shape (N, n)

    ``format``: "auto" (CBOR when cbor2 is importable, else JSON), "json" or "cbor"; both
    carry doubles exactly. The connection is kept alive; a Client is not thread-safe.
    Errors of the server raise chaindyn.ProblemError.
    """

    def __init__(self, url="http://127.0.0.1:8080", api_key=None, timeout=60.0, format="auto"):
        self._t = Transport(url, api_key=api_key, timeout=timeout, fmt=format)
        self.url = self._t.base_url

    def close(self):
        self._t.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # ---- plumbing -------------------------------------------------------------------------
    def request(self, method, path, doc=None, query=None, accept=None):
        """Sends a document (dict) to a route; returns the decoded answer (or bytes)."""
        body = ctype = None
        if doc is not None:
            ctype, body = self._t.encode(doc)
        resp = self._t.request(method, path, body=body, content_type=ctype, query=query, accept=accept)
        return resp

    def _doc(self, method, path, doc=None, query=None):
        return self.request(method, path, doc, query).document()

    def _query(self, path, top, states):
        """POST one state (states is a dict) or a batch (a list of dicts): the answer(s)."""
        if isinstance(states, dict):
            return self._doc("POST", path, _drop_none({**top, **states}))
        body = _drop_none(top)
        body["states"] = [_drop_none(s) for s in states]
        return self._doc("POST", path, body)["results"]

    @staticmethod
    def _states(arrays):
        """{name: array}: one dict (all 1-D) or a list of dicts (2-D rows; 1-D broadcast)."""
        arrays = {k: (None if v is None else _vec(v, k)) for k, v in arrays.items()}
        batch = [a.shape[0] for a in arrays.values() if a is not None and a.ndim == 2]
        if not batch:
            return {k: _list(v) for k, v in arrays.items()}
        n = batch[0]
        if any(b != n for b in batch):
            raise ValueError("the 2-D inputs have different numbers of rows (states)")
        out = [{} for _ in range(n)]
        for k, a in arrays.items():
            if a is None:
                continue
            rows = a.tolist() if a.ndim == 2 else [a.tolist()] * n
            for s, r in zip(out, rows):
                s[k] = r
        return out

    # ---- dynamics -------------------------------------------------------------------------
    def inverse_dynamics(self, robot, q, qd, qdd, f_tip=None, gravity=None, explain=False, tip_frame=None):
        """tau = M(q) qdd + c(q, qd) + g(q) + J^T(q) F_tip (N m | N).

        q, qd, qdd: (n,) for one state or (N, n) for a batch (a 1-D array is used for every
        row). f_tip: (6,) wrench (m, f) in the tip frame, or (N, 6) per state. Returns tau,
        (n,) or (N, n); with explain=True, (tau, links) where links lists every term of the
        recursion per body (numpy 6-vectors), one list per state for a batch.
        """
        f = None if f_tip is None else _vec(f_tip, "f_tip")
        per_state = f is not None and f.ndim == 2
        st = self._states({"q": q, "qd": qd, "qdd": qdd, **({"f_tip": f} if per_state else {})})
        top = {"robot": _robot(robot), "gravity": _list(gravity), "tip_frame": tip_frame,
               "f_tip": None if per_state else _list(f), "explain": True if explain else None}
        ans = self._query("/inverse-dynamics", top, st)
        if isinstance(ans, dict):
            tau = np.asarray(ans["tau"], dtype=float)
            return (tau, _links(ans.get("links", []))) if explain else tau
        tau = np.asarray([a["tau"] for a in ans], dtype=float)
        return (tau, [_links(a.get("links", [])) for a in ans]) if explain else tau

    def mass_matrix(self, robot, q, method="crba"):
        """M(q), (n, n) or (N, n, n). method: "crba" (the server's default) or "newton_euler"."""
        st = self._states({"q": q})
        top = {"robot": _robot(robot), "method": None if method == "crba" else method}
        ans = self._query("/mass-matrix", top, st)
        return _stack(ans, "mass_matrix")

    def forward_dynamics(self, robot, q, qd, tau, f_tip=None, gravity=None, tip_frame=None, method="aba"):
        """qdd = M^-1 (tau - c - g - J^T F_tip), (n,) or (N, n). method: "aba" or "newton_euler"."""
        f = None if f_tip is None else _vec(f_tip, "f_tip")
        per_state = f is not None and f.ndim == 2
        st = self._states({"q": q, "qd": qd, "tau": tau, **({"f_tip": f} if per_state else {})})
        top = {"robot": _robot(robot), "gravity": _list(gravity), "tip_frame": tip_frame,
               "f_tip": None if per_state else _list(f), "method": None if method == "aba" else method}
        return _stack(self._query("/forward-dynamics", top, st), "qdd")

    def bias_forces(self, robot, q, qd, f_tip=None, gravity=None, tip_frame=None):
        """BiasForces(c, g, jt_f), each (n,) or (N, n)."""
        f = None if f_tip is None else _vec(f_tip, "f_tip")
        per_state = f is not None and f.ndim == 2
        st = self._states({"q": q, "qd": qd, **({"f_tip": f} if per_state else {})})
        top = {"robot": _robot(robot), "gravity": _list(gravity), "tip_frame": tip_frame,
               "f_tip": None if per_state else _list(f)}
        ans = self._query("/bias-forces", top, st)
        return BiasForces(_stack(ans, "c"), _stack(ans, "g"), _stack(ans, "jt_f"))

    # ---- kinematics -----------------------------------------------------------------------
    def forward_kinematics(self, robot, q, frame=None):
        """T_{0,frame}(q): (4, 4) or (N, 4, 4). frame: default the robot's tip."""
        top = {"robot": _robot(robot), "frame": frame}
        return _stack(self._query("/forward-kinematics", top, self._states({"q": q})), "transform")

    def jacobian(self, robot, q, frame=None, kind="space"):
        """J (6, n) or (N, 6, n), rows angular first. kind: "space" (V_s = J_s qd) or "body"."""
        top = {"robot": _robot(robot), "frame": frame, "kind": kind}
        return _stack(self._query("/jacobian", top, self._states({"q": q})), "jacobian")

    def inverse_kinematics(self, robot, target, q0=None, frame=None, kind=None, eomg=None, ev=None,
                           max_iterations=None, damping=None, clamp_to_limits=None):
        """Newton-Raphson IK (book 6.2) to target (4, 4), or a batch of targets (N, 4, 4).

        Returns IKResult(q, success, iterations, error_omega, error_v, frame).
        """
        T = np.asarray(target, dtype=float)
        top = {"robot": _robot(robot), "frame": frame, "kind": kind, "eomg": eomg, "ev": ev,
               "max_iterations": max_iterations, "damping": damping, "clamp_to_limits": clamp_to_limits}
        if T.ndim == 2:
            st = {"target": T.tolist(), "q0": _list(q0)}
        elif T.ndim == 3:
            q0a = None if q0 is None else np.broadcast_to(np.asarray(q0, dtype=float), (T.shape[0], np.shape(q0)[-1]))
            st = [{"target": T[k].tolist(), "q0": None if q0a is None else q0a[k].tolist()} for k in range(T.shape[0])]
        else:
            raise ValueError("target must be (4, 4) or (N, 4, 4)")
        ans = self._query("/inverse-kinematics", top, st)
        if isinstance(ans, dict):
            return IKResult(np.asarray(ans["q"], dtype=float), bool(ans["success"]), int(ans["iterations"]),
                            float(ans["error_omega"]), float(ans["error_v"]), ans.get("frame"), ans.get("reason", ""))
        return IKResult(np.asarray([a["q"] for a in ans], dtype=float),
                        np.asarray([a["success"] for a in ans], dtype=bool),
                        np.asarray([a["iterations"] for a in ans], dtype=int),
                        np.asarray([a["error_omega"] for a in ans], dtype=float),
                        np.asarray([a["error_v"] for a in ans], dtype=float),
                        ans[0].get("frame") if ans else frame, [a.get("reason", "") for a in ans])

    # ---- trajectories (book chapter 9) ----------------------------------------------------
    def trajectory(self, kind, start, end, duration, scaling="quintic", samples=None, dt=None, robot=None,
                   inverse_kinematics=None, frame=None, q0=None):
        """POST /trajectory: the book's time scalings and joint, screw or Cartesian trajectories.

        kind: "joint" (start, end joint vectors) or "screw" / "cartesian" (start, end 4 x 4 poses
        in {s}); scaling: "cubic" or "quintic"; exactly one of samples (t_i = i Tf / (samples - 1))
        or dt (t_k = k dt, the last sample at t = duration). Returns a dict of numpy arrays:
        t, s, sdot, sddot and q, qd, qdd (joint) or poses (K, 4, 4); with a robot and
        inverse_kinematics=True also q (K, n) and success (K,).
        """
        doc = _drop_none({"robot": None if robot is None else _robot(robot), "kind": kind,
                          "start": np.asarray(start, dtype=float).tolist(),
                          "end": np.asarray(end, dtype=float).tolist(), "duration": duration,
                          "scaling": scaling, "samples": samples, "dt": dt,
                          "inverse_kinematics": inverse_kinematics, "frame": frame, "q0": _list(q0)})
        ans = self._doc("POST", "/trajectory", doc)
        return {k: np.asarray(v, dtype=bool if k == "success" else float) for k, v in ans.items()}

    def time_optimal(self, robot, waypoints=None, trajectory=None, tau_max=None, qd_max=None, gravity=None,
                     grid=None):
        """POST /time-optimal: the minimum-time rest-to-rest time scaling of a path under torque limits.

        The path: waypoints (K, n), joined by a natural cubic spline in s, or trajectory (a
        /trajectory request as a dict: its path). tau_max: default the URDF effort limits.
        Returns a dict: duration, method, switches (list of s) and numpy arrays t, s, sdot, sddot
        (grid,) and q, qd, qdd, tau (grid, n).
        """
        if (waypoints is None) == (trajectory is None):
            raise ValueError("give exactly one of waypoints or trajectory")
        path = ({"q": np.asarray(waypoints, dtype=float).tolist()} if waypoints is not None
                else {"trajectory": trajectory})
        doc = _drop_none({"robot": _robot(robot), "path": path, "tau_max": _list(tau_max), "qd_max": _list(qd_max),
                          "gravity": _list(gravity), "grid": grid})
        ans = self._doc("POST", "/time-optimal", doc)
        out = {k: (v if k in ("duration", "method", "switches") else np.asarray(v, dtype=float)) for k, v in ans.items()}
        out["switches"] = list(ans["switches"])
        return out

    # ---- pictures -------------------------------------------------------------------------
    def render(self, robot, q, width=None, height=None, camera=None, grid=None, triads=None, **fields):
        """A PNG of the robot at q (bytes). camera: {"position", "target", "up", "fov_deg"}."""
        qa = _vec(q, "q")
        if qa.ndim != 1:
            raise ValueError("render draws one state: q must be a vector")
        doc = _drop_none({"robot": _robot(robot), "q": qa.tolist(), "width": width, "height": height,
                          "camera": camera, "grid": grid, "triads": triads, **fields})
        return self.request("POST", "/render", doc, accept="image/png").body

    # ---- simulations ----------------------------------------------------------------------
    def simulate(self, robot, q0, qd0=None, dt=0.001, steps=None, duration=None, integrator=None,
                 torques=None, render=None, wait=True, **fields):
        """Integrates the forward dynamics: a Simulation.

        torques: a dict as the API has it ({"constant": ..}, {"table": ..}, {"controller": ..})
        or an (n,) array (constant torques). render: a dict ({"fps", "width", "height",
        "camera"}) or True (30 fps, 640 x 480). Other fields of /simulate (record_every,
        gravity, f_tip, joint_friction, and newer ones) pass through as keyword arguments.
        wait=False asks for an asynchronous job (see Simulation.status/wait/cancel).
        """
        if torques is not None and not isinstance(torques, dict):
            torques = {"constant": _list(torques)}
        if render is True:
            render = {}
        elif render is False:
            render = None
        doc = _drop_none({"robot": _robot(robot), "q0": _list(q0), "qd0": _list(qd0), "dt": dt, "steps": steps,
                          "duration": duration, "integrator": integrator, "torques": torques, "render": render,
                          **{k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in fields.items()}})
        return self.simulate_request(doc, wait=wait)

    def simulate_request(self, doc, wait=True):
        """POSTs a /simulate document as it is (e.g. read from a JSON file): a Simulation.

        wait=False adds "async": true (a job: 202 + Location). A server without jobs
        refuses the field; the request is then sent again without it and the Simulation is
        complete at once (its .asynchronous is False).
        """
        doc = dict(doc)
        if not wait:
            try:
                resp = self.request("POST", "/simulate", {**doc, "async": True})
            except ProblemError as e:
                if not (e.status == 400 and e.pointer == "/async"):
                    raise
                resp = self.request("POST", "/simulate", doc)
        else:
            resp = self.request("POST", "/simulate", doc)
        return Simulation(self, resp.document(), asynchronous=resp.status == 202,
                          location=resp.headers.get("location"))

    def simulation(self, sim_id, fields=None):
        """GET /simulations/{id} (fields: e.g. ["t", "q"] for only those arrays)."""
        q = {"fields": ",".join(fields)} if fields else None
        return Simulation(self, self._doc("GET", f"/simulations/{sim_id}", query=q), asynchronous=False)

    def simulations(self, limit=None, after=None):
        """GET /simulations: the stored simulations, newest first (list of dicts)."""
        return self._doc("GET", "/simulations", query={"limit": limit, "after": after})["simulations"]

    def delete_simulation(self, sim_id):
        """DELETE /simulations/{id}: cancels a running job or deletes a result."""
        self.request("DELETE", f"/simulations/{sim_id}")

    # ---- robots ---------------------------------------------------------------------------
    def robots(self):
        """GET /robots: [{"name", "dof", "source", "mass", "tip_frame", "url"}]."""
        return self._doc("GET", "/robots")["robots"]

    def robot(self, name):
        """GET /robots/{name}: the description (joints, links, frames, meshes, warnings, ...)."""
        return self._doc("GET", f"/robots/{name}")

    def robot_urdf(self, name):
        """GET /robots/{name}/urdf: the stored URDF text."""
        return self.request("GET", f"/robots/{name}/urdf", accept="application/xml").body.decode("utf-8")

    def delete_robot(self, name):
        """DELETE /robots/{name} (uploaded robots only)."""
        self.request("DELETE", f"/robots/{name}")

    def upload_robot(self, name, urdf_path, package_dirs=None, include_collision=False, allow_missing=False):
        """Uploads the URDF at urdf_path with the mesh files its <visual>s name: the description.

        Meshes are found as ROS does (chaindyn.packages: package:// through package_dirs or the
        package.xml of the folders enclosing the URDF, file://, relative paths) and sent as
        multipart parts whose filename is exactly the URDF's <mesh filename> string. A server
        that takes parts only under relative paths (before URI-named parts) gets the meshes
        under their path inside the package and a copy of the URDF whose mesh URIs name those
        paths. The files a mesh references beside itself go with it, named beside its part: an
        OBJ's MTL libraries (``mtllib``), the textures they name (``map_Kd`` ...) and a COLLADA
        file's images (``<init_from>``), when they exist locally and are .mtl, .png or .jpg files
        (chaindyn.packages.companion_files). A mesh that cannot be found locally is a
        FileNotFoundError unless allow_missing.
        """
        text, refs = packages.find_meshes(urdf_path, package_dirs, include_collision)
        missing = [r for r in refs if r.path is None]
        if missing and not allow_missing:
            lines = "\n".join(f"  {r.uri}  (looked at {r.searched})" for r in missing)
            raise FileNotFoundError(f"{len(missing)} mesh(es) of {urdf_path} not found "
                                    f"(give package_dirs=[...] or allow_missing=True):\n{lines}")
        found = [r for r in refs if r.path is not None]
        contents = {r.uri: Path(r.path).read_bytes() for r in found}
        # What each mesh references beside itself (an OBJ's .mtl, textures), sent beside it.
        companions = {r.uri: packages.companion_files(r.path) for r in found}

        def parts(mesh_names):
            out, taken = [], set()
            for r in found:
                out.append((mesh_names[r.uri], contents[r.uri]))
                taken.add(mesh_names[r.uri])
            for r in found:
                for rel, local in companions[r.uri]:
                    part = packages.companion_name(mesh_names[r.uri], rel)
                    if part not in taken:  # two meshes sharing one .mtl send it once
                        taken.add(part)
                        out.append((part, local.read_bytes()))
            return out

        plain = all(packages.relative_names([r])[r.uri] == r.uri for r in found)
        try:
            return self._upload(name, text, parts({r.uri: r.uri for r in found}))
        except ProblemError as e:
            # Today's server: parts named by a URI are "not a safe relative path".
            if plain or not (e.status == 400 and "safe relative path" in e.detail):
                raise
        names = packages.relative_names(found)
        return self._upload(name, packages.rewrite_uris(text, names), parts(names))

    def _upload(self, name, urdf_text, files):
        fields = [("urdf", "robot.urdf", urdf_text.encode("utf-8"))]
        fields += [("mesh", fname, data) for fname, data in files]
        ctype, body = multipart(fields)
        resp = self._t.request("POST", "/robots", body=body, content_type=ctype, query={"name": name},
                               accept="application/json")
        return resp.document()

    # ---- operations -----------------------------------------------------------------------
    def healthz(self):
        return self._doc("GET", "/healthz")

    def openapi(self):
        return self._doc("GET", "/openapi.json")


def _stack(ans, key):
    if isinstance(ans, dict):
        return np.asarray(ans[key], dtype=float)
    return np.asarray([a[key] for a in ans], dtype=float)


def _links(links):
    return [{k: (np.asarray(v, dtype=float) if isinstance(v, list) else v) for k, v in l.items()} for l in links]


# Every route of the API and the method that calls it (tests/python check this against the
# server's /openapi.json, so a route the server adds fails the tests until the client has it).
ROUTES = {
    "GET /": None,  # the HTML index of the endpoints, for people
    "GET /healthz": "healthz",
    "GET /metrics": None,  # Prometheus text, for the scraper
    "GET /openapi.json": "openapi",
    "GET /robots": "robots",
    "POST /robots": "upload_robot",
    "GET /robots/{name}": "robot",
    "DELETE /robots/{name}": "delete_robot",
    "GET /robots/{name}/urdf": "robot_urdf",
    "POST /inverse-dynamics": "inverse_dynamics",
    "POST /mass-matrix": "mass_matrix",
    "POST /forward-dynamics": "forward_dynamics",
    "POST /bias-forces": "bias_forces",
    "POST /forward-kinematics": "forward_kinematics",
    "POST /jacobian": "jacobian",
    "POST /inverse-kinematics": "inverse_kinematics",
    "POST /trajectory": "trajectory",
    "POST /time-optimal": "time_optimal",
    "POST /simulate": "simulate",
    "GET /simulations": "simulations",
    "GET /simulations/{id}": "simulation",
    "DELETE /simulations/{id}": "delete_simulation",
    "GET /simulations/{id}/frames/{k}.png": "Simulation.frame",
    "GET /simulations/{id}/plot.svg": "Simulation.plot_svg",
    "GET /simulations/{id}/view": "Simulation.view_url",
    "POST /render": "render",
}
