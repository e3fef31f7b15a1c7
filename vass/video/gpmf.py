"""GoPro's GPMF telemetry format, decoded from the bytes of one payload.

A payload (one sample of an MP4's "GoPro MET" track, about one second) is a tree of KLV
entries, all big-endian: a four-character key, a one-byte type, a one-byte structure size, a
16-bit repeat count, then ``size x repeat`` bytes of data padded to a multiple of 4.  Type 0
means the data are further KLV entries (``DEVC`` a device, ``STRM`` a stream inside it).  In a
stream, ``SCAL`` divides the stream's numbers and the other keys carry its samples (``SHUT``
exposure in s, ``ISOE`` ISO, ``ISOG`` gain, ``SROT`` read-out in ms) or its settings (``VFOV``,
``EISA``/``EISE``, ``MINF``, ``DVNM`` as text).

Only what vass uses is decoded: numbers of the fixed-size numeric types and text; structures
of other types (``?``, GUIDs, dates) are skipped by their declared length.  Decoding each MET
sample on its own keeps every value with the sample, and so with the time, it came in.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field

# GPMF type byte -> struct format of one element.
_NUMERIC = {"b": "b", "B": "B", "s": "h", "S": "H", "l": "i", "L": "I", "j": "q", "J": "Q",
            "f": "f", "d": "d"}
# Fixed-point types: 32-bit Q15.16 and 64-bit Q31.32, as (format, divisor).
_FIXED = {"q": ("i", 65536.0), "Q": ("q", 4294967296.0)}
NESTED = 0


class GpmfError(ValueError):
    """The bytes are not GPMF (a header runs past the end, or a key is not text)."""


@dataclass
class Payload:
    """What one GPMF payload says.

    Attributes
    ----------
    numbers
        Per key, every number of that key in the payload, in order; a stream's samples (its
        last entry) divided by its SCAL when that is a single number.
    texts
        Per key, the first non-empty text of that key.
    keys
        Every key met, in order (nested ones included).
    """

    numbers: dict[str, list[float]] = field(default_factory=dict)
    texts: dict[str, str] = field(default_factory=dict)
    keys: list[str] = field(default_factory=list)


def _entries(data: bytes, start: int, end: int):
    """(key, type, size, repeat, data start, data end) of each KLV entry in data[start:end]."""
    at = start
    while at + 8 <= end:
        key_bytes = data[at:at + 4]
        if key_bytes == b"\0\0\0\0":  # padding at the end of a payload
            return
        try:
            key = key_bytes.decode("ascii")
        except UnicodeDecodeError:
            raise GpmfError(f"not a GPMF key at byte {at}: {key_bytes!r}") from None
        if not all(c.isalnum() or c == " " for c in key):
            raise GpmfError(f"not a GPMF key at byte {at}: {key_bytes!r}")
        kind, size, repeat = data[at + 4], data[at + 5], struct.unpack(">H", data[at + 6:at + 8])[0]
        length = size * repeat
        body = at + 8
        if body + length > end:
            raise GpmfError(f"GPMF entry {key} at byte {at} runs past the end of its payload")
        yield key, kind, size, repeat, body, body + length
        at = body + (length + 3) // 4 * 4


def _numbers(kind: str, size: int, raw: bytes) -> list[float] | None:
    """The numbers of one entry of a numeric type, None for other types."""
    if kind in _NUMERIC:
        fmt = _NUMERIC[kind]
        divisor = 1.0
    elif kind in _FIXED:
        fmt, divisor = _FIXED[kind]
    else:
        return None
    width = struct.calcsize(fmt)
    if size % width or not raw:
        return None
    count = len(raw) // width
    return [v / divisor for v in struct.unpack(f">{count}{fmt}", raw[:count * width])]


def _text(raw: bytes) -> str:
    return raw.split(b"\0", 1)[0].decode("latin-1").strip()


def _walk(data: bytes, start: int, end: int, payload: Payload) -> None:
    scale: list[float] | None = None
    pending: list[tuple[str, list[float]]] = []
    for key, kind_byte, size, _repeat, body, stop in _entries(data, start, end):
        payload.keys.append(key)
        if kind_byte == NESTED:
            _walk(data, body, stop, payload)
            continue
        kind = chr(kind_byte)
        raw = data[body:stop]
        if kind == "c":
            text = _text(raw)
            if text and key not in payload.texts:
                payload.texts[key] = text
            continue
        values = _numbers(kind, size, raw)
        if values is None:
            continue
        if key == "SCAL":
            scale = values
        else:
            pending.append((key, values))
    # A stream's samples are its last entry; SCAL scales them only (not TSMP, TICK...).  A
    # SCAL of one divisor per axis is left unapplied: vass reads no multi-axis stream.
    divisor = scale[0] if scale and len(scale) == 1 and scale[0] else 1.0
    for index, (key, values) in enumerate(pending):
        last = index == len(pending) - 1
        payload.numbers.setdefault(key, []).extend(
            v / divisor if last else v for v in values)


def decode_payload(data: bytes) -> Payload:
    """Decode one GPMF payload (or several concatenated).

    Raises
    ------
    GpmfError
        If the bytes are not GPMF.
    """
    payload = Payload()
    _walk(bytes(data), 0, len(data), payload)
    return payload


def split_payloads(data: bytes) -> list[bytes]:
    """The top-level ``DEVC`` entries of concatenated payloads, one bytes object each."""
    out = []
    for key, _kind, _size, _repeat, body, stop in _entries(data, 0, len(data)):
        if key == "DEVC":
            out.append(bytes(data[body - 8:(stop + 3) // 4 * 4]))
    return out
