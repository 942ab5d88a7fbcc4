"""The few CBOR (RFC 8949) encodings the load scripts send: text, float64, unsigned ints,
arrays, maps, and RFC 8746 typed arrays of float64 (tag 86, little endian). Standard library
only, so the scripts run wherever python3 does."""
import struct


def cbor_head(major, v):
    if v < 24: return bytes([major << 5 | v])
    if v < 256: return bytes([major << 5 | 24, v])
    if v < 65536: return bytes([major << 5 | 25]) + struct.pack(">H", v)
    return bytes([major << 5 | 26]) + struct.pack(">I", v)


class Typed(list):
    """A list of doubles sent as an RFC 8746 typed array (tag 86: float64, little endian)."""


def cbor(x):
    if isinstance(x, str):
        b = x.encode(); return cbor_head(3, len(b)) + b
    if isinstance(x, float): return b"\xfb" + struct.pack(">d", x)
    if isinstance(x, bool): raise TypeError(x)
    if isinstance(x, int) and x >= 0: return cbor_head(0, x)
    if isinstance(x, Typed):
        b = struct.pack("<%dd" % len(x), *x); return b"\xd8\x56" + cbor_head(2, len(b)) + b
    if isinstance(x, list): return cbor_head(4, len(x)) + b"".join(cbor(e) for e in x)
    if isinstance(x, dict): return cbor_head(5, len(x)) + b"".join(cbor(k) + cbor(v) for k, v in x.items())
    raise TypeError(x)
