"""The HTTP transport: one persistent connection, JSON or CBOR bodies, problem documents.

Standard library only (http.client); CBOR through cbor2 when it is importable.
"""
from __future__ import annotations

import http.client
import json
import uuid
from urllib.parse import urlsplit, quote

try:  # CBOR is optional: the server speaks JSON to everyone
    import cbor2 as _cbor2
except ImportError:  # pragma: no cover - depends on the installation
    _cbor2 = None

HAVE_CBOR = _cbor2 is not None


class ProblemError(Exception):
    """An error answer of the server: its RFC 9457 problem document.

    ``status`` (int), ``title``, ``detail``, ``pointer`` (JSON pointer to the failing field of
    the request, or None), ``type``, ``instance``, ``limit`` (dict or None), ``retry_after``
    (seconds, from the Retry-After header, or None) and ``problem`` (the whole document).
    """

    def __init__(self, status, problem, headers=None):
        self.problem = dict(problem)
        self.status = int(problem.get("status", status))
        self.title = problem.get("title", "")
        self.detail = problem.get("detail", "")
        self.pointer = problem.get("pointer")
        self.type = problem.get("type", "")
        self.instance = problem.get("instance")
        self.limit = problem.get("limit")
        self.headers = dict(headers or {})
        retry = self.headers.get("retry-after")
        self.retry_after = float(retry) if retry and retry.replace(".", "", 1).isdigit() else None
        where = f" at {self.pointer}" if self.pointer else ""
        super().__init__(f"{self.status} {self.title}{where}: {self.detail}")


class Response:
    """Status, headers (lower-case names) and body bytes of one answer."""

    def __init__(self, status, headers, body):
        self.status = status
        self.headers = headers
        self.body = body

    @property
    def content_type(self):
        return self.headers.get("content-type", "").split(";")[0].strip().lower()

    def document(self):
        """The body decoded by its Content-Type (JSON or CBOR)."""
        if self.content_type == "application/cbor":
            if _cbor2 is None:
                raise RuntimeError("the server answered CBOR but cbor2 is not installed")
            return _cbor2.loads(self.body)
        return json.loads(self.body.decode("utf-8")) if self.body else None


def multipart(fields):
    """Encodes [(name, filename or None, bytes)] as multipart/form-data: (content_type, body)."""
    boundary = "chaindyn-" + uuid.uuid4().hex
    out = bytearray()
    for name, filename, data in fields:
        out += f"--{boundary}\r\n".encode()
        disposition = f'form-data; name="{_quote_param(name)}"'
        if filename is not None:
            disposition += f'; filename="{_quote_param(filename)}"'
        out += f"Content-Disposition: {disposition}\r\n".encode("utf-8")
        out += b"Content-Type: application/octet-stream\r\n\r\n"
        out += data
        out += b"\r\n"
    out += f"--{boundary}--\r\n".encode()
    return f"multipart/form-data; boundary={boundary}", bytes(out)


def _quote_param(s):
    # A quoted-string parameter: the URDF's URIs carry no quotes or newlines in practice;
    # refuse rather than send a part the server would split differently.
    if any(c in s for c in '"\r\n'):
        raise ValueError(f"a multipart name or filename cannot contain quotes or newlines: {s!r}")
    return s


class Transport:
    """One keep-alive connection to the server (not thread-safe: one Client per thread)."""

    def __init__(self, url, api_key=None, timeout=60.0, fmt="auto"):
        parts = urlsplit(url if "://" in url else "http://" + url)
        if parts.scheme not in ("http", "https"):
            raise ValueError(f"url must be http:// or https://, not {url!r}")
        self.scheme = parts.scheme
        self.host = parts.hostname or "127.0.0.1"
        self.port = parts.port or (443 if self.scheme == "https" else 80)
        self.prefix = parts.path.rstrip("/")
        self.base_url = f"{self.scheme}://{parts.netloc}{self.prefix}"
        self.api_key = api_key
        self.timeout = timeout
        if fmt == "auto":
            fmt = "cbor" if HAVE_CBOR else "json"
        if fmt not in ("json", "cbor"):
            raise ValueError('format must be "auto", "json" or "cbor"')
        if fmt == "cbor" and not HAVE_CBOR:
            raise ValueError('format="cbor" needs the cbor2 package (Debian: python3-cbor2)')
        self.format = fmt
        self._conn = None

    def close(self):
        if self._conn is not None:
            self._conn.close()
            self._conn = None

    def _connection(self):
        if self._conn is None:
            cls = http.client.HTTPSConnection if self.scheme == "https" else http.client.HTTPConnection
            self._conn = cls(self.host, self.port, timeout=self.timeout)
        return self._conn

    def encode(self, doc):
        if self.format == "cbor":
            return "application/cbor", _cbor2.dumps(doc)
        return "application/json", json.dumps(doc, allow_nan=False).encode("utf-8")

    def request(self, method, path, body=None, content_type=None, accept=None, query=None):
        """Sends one request; returns a Response for 2xx/3xx, raises ProblemError otherwise."""
        target = self.prefix + path
        if query:
            target += "?" + "&".join(f"{quote(str(k))}={quote(str(v), safe='')}" for k, v in query.items()
                                     if v is not None)
        headers = {"Accept": accept or ("application/cbor" if self.format == "cbor" else "application/json")}
        if self.api_key:
            headers["Authorization"] = f"Bearer {self.api_key}"
        if body is not None:
            headers["Content-Type"] = content_type or "application/octet-stream"
        # A kept-alive connection the server closed while idle fails on first use: one retry on
        # a fresh connection (the request never reached the server's handler).
        for attempt in (0, 1):
            conn = self._connection()
            try:
                conn.request(method, target, body=body, headers=headers)
                raw = conn.getresponse()
                data = raw.read()
                break
            except (http.client.RemoteDisconnected, ConnectionResetError, BrokenPipeError,
                    http.client.CannotSendRequest, http.client.ResponseNotReady):
                self.close()
                if attempt == 1:
                    raise
            except BaseException:
                self.close()
                raise
        hdrs = {k.lower(): v for k, v in raw.getheaders()}
        if raw.will_close:
            self.close()
        resp = Response(raw.status, hdrs, data)
        if resp.status >= 400:
            raise ProblemError(resp.status, _problem_of(resp), hdrs)
        return resp


def _problem_of(resp):
    """The problem document of an error answer, or one made from whatever came instead."""
    try:
        doc = resp.document() if resp.content_type.endswith("json") or resp.content_type.endswith("cbor") else None
    except (ValueError, RuntimeError):
        doc = None
    if isinstance(doc, dict) and "status" in doc:
        return doc
    text = resp.body[:500].decode("utf-8", "replace").strip()
    return {"status": resp.status, "title": http.client.responses.get(resp.status, "error"),
            "detail": text or "(no body)", "type": "about:blank"}
