"""chaindyn.Simulation: a stored simulation result (or a running job) of POST /simulate."""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ._http import ProblemError

_ARRAYS = ("t", "q", "qd", "qdd", "tau", "energy")


class Simulation:
    """The answer of POST /simulate or GET /simulations/{id}.

    Arrays (numpy): ``t`` (K,), ``q``, ``qd``, ``qdd``, ``tau`` (K, n), ``energy`` (K,);
    ``warnings``, ``events`` (lists as the server gives them), ``ok``, ``message``,
    ``failed_step``, ``id``, ``url``, ``view_url`` and ``plot_url`` (absolute URLs),
    ``frame_urls``, ``doc`` (the whole answer). Pictures: ``frame(k) -> bytes``,
    ``save_frames(folder)``, ``plot_svg() -> str``.

    A job (``simulate(..., wait=False)`` on a server with jobs; ``asynchronous`` True):
    ``status()`` asks the server ("queued", "running", "done", "failed", "cancelled"),
    ``progress`` (0..1, as of the last status), ``wait()`` polls until it ends and loads the
    result, ``cancel()`` cancels it (DELETE).
    """

    def __init__(self, client, doc, asynchronous=False, location=None):
        self._client = client
        self.asynchronous = asynchronous
        self.id = doc.get("id")
        url = doc.get("url") or location or f"/simulations/{self.id}"
        # The server gives paths; an absolute URL (a proxy's Location) is taken as its path.
        self.url = "/" + url.split("://", 1)[1].split("/", 1)[1] if "://" in url else url
        self.progress = 1.0 if not asynchronous else float(doc.get("progress", 0.0) or 0.0)
        self._status = doc.get("status", "done" if not asynchronous else "queued")
        self._load(doc)

    def _load(self, doc):
        self.doc = doc
        for k in _ARRAYS:
            setattr(self, k, np.asarray(doc[k], dtype=float) if k in doc else None)
        self.warnings = doc.get("warnings", [])
        self.events = doc.get("events", [])
        self.ok = doc.get("ok")
        self.message = doc.get("message")
        self.failed_step = doc.get("failed_step")
        self.reason = doc.get("reason")
        self.joints = doc.get("joints", [])
        self.frame_urls = list(doc.get("frames", []))
        base = self._client.url
        self.view_url = base + doc.get("view_url", self.url + "/view")
        self.plot_url = base + doc.get("plot_url", self.url + "/plot.svg")

    def __repr__(self):
        n = 0 if self.t is None else len(self.t)
        return f"<chaindyn.Simulation {self.id} {self._status} records={n}>"

    # ---- jobs -----------------------------------------------------------------------------
    def status(self):
        """Asks the server; when the job is done, the result is loaded. Returns the status."""
        doc = self._client._doc("GET", self.url)
        self._status = doc.get("status", "done")
        self.reason = doc.get("reason") or doc.get("message")
        if "progress" in doc:
            self.progress = float(doc["progress"])
        if self._status == "done" or "joints" in doc:  # a result: done, or failed (ok false) with its records
            self.progress = 1.0 if self._status == "done" else self.progress
            self._load(doc)
        return self._status

    def wait(self, timeout=None, poll=0.2):
        """Polls status() until the job ends; returns self.

        A run that stopped early (status "failed", ok False, reason e.g. "diverged") is returned
        with its records; a job that failed without a result, or was cancelled, raises RuntimeError.
        """
        deadline = None if timeout is None else time.monotonic() + timeout
        while self.asynchronous and self._status not in ("done", "failed", "cancelled"):
            if deadline is not None and time.monotonic() > deadline:
                raise TimeoutError(f"simulation {self.id} still {self._status} after {timeout} s")
            time.sleep(poll)
            self.status()
        if self._status in ("failed", "cancelled") and not (self._status == "failed" and self.ok is False):
            why = f": {self.reason}" if getattr(self, "reason", None) else ""
            raise RuntimeError(f"simulation {self.id} {self._status}{why}")
        return self

    def cancel(self):
        """DELETE /simulations/{id}: cancels a job (or deletes a finished result)."""
        self._client.request("DELETE", self.url)
        self._status = "cancelled"

    # ---- pictures -------------------------------------------------------------------------
    def frame(self, k):
        """Frame k as PNG bytes (time k / fps)."""
        return self._client.request("GET", f"{self.url}/frames/{int(k)}.png", accept="image/png").body

    def save_frames(self, folder):
        """Writes every frame as folder/frame_00000.png, ...; returns the paths.

        The frames listed in the answer (render requested), else every frame the server has
        for it (30 fps by default), fetched until the first 404.
        """
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        paths = []
        k = 0
        while True:
            if self.frame_urls and k >= len(self.frame_urls):
                break
            try:
                png = self.frame(k)
            except ProblemError as e:
                if e.status == 404 and not self.frame_urls and k > 0:
                    break
                raise
            p = folder / f"frame_{k:05d}.png"
            p.write_bytes(png)
            paths.append(p)
            k += 1
        return paths

    def plot_svg(self):
        """The plot of joint positions, torques and energy against time (SVG text)."""
        return self._client.request("GET", f"{self.url}/plot.svg", accept="image/svg+xml").body.decode("utf-8")
