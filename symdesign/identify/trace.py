"""A measured trace: the CSV ``symdesign identify`` reads, checked once.

The header names the columns; ``t`` (seconds, strictly increasing) and ``u`` (the motor
force, held from its sample to the next) are required, with at least one of ``q``
(position, an encoder's quantized count is fine) and ``v`` (velocity).  Other columns
(``r``, ``y``, ``c`` of a ``symdesign simulate --trace`` file) are ignored, and so are
lines starting with ``#`` (the true-plant comment such a file may carry).

Examples
--------
>>> import tempfile, os
>>> with tempfile.TemporaryDirectory() as d:
...     p = os.path.join(d, "x.csv")
...     _ = open(p, "w").write("t,u,q\\n" + "".join(f"{k * 0.01},0.5,{k * 1e-3}\\n" for k in range(30)))
...     tr = read_trace(p)
>>> tr.samples, tr.has_q, tr.has_v
(30, True, False)
"""

from __future__ import annotations

import csv
import io
import math
import os
import stat
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from symdesign.errors import ConfigError

__all__ = ["TraceError", "MeasuredTrace", "read_trace", "MIN_SAMPLES", "MAX_TRACE_BYTES"]

#: The fewest rows a trace may have: fewer cannot determine the parameters and their intervals.
MIN_SAMPLES = 20
#: The largest trace file read (about four million rows of seven columns).
MAX_TRACE_BYTES = 256 << 20


class TraceError(ConfigError):
    """A measured trace cannot be read or used (missing column, NaN, time not increasing, too short)."""


@dataclass(frozen=True)
class MeasuredTrace:
    """The columns of a trace: ``t``, ``u`` and ``q`` and/or ``v`` (``None`` when absent)."""

    t: np.ndarray
    u: np.ndarray
    q: np.ndarray | None
    v: np.ndarray | None

    @property
    def samples(self) -> int:
        return int(len(self.t))

    @property
    def has_q(self) -> bool:
        return self.q is not None

    @property
    def has_v(self) -> bool:
        return self.v is not None


def read_trace(path: str | os.PathLike[str]) -> MeasuredTrace:
    """Read and check the trace CSV at ``path``.

    Raises
    ------
    TraceError
        The file is missing, not a regular file, not CSV with a header naming ``t``,
        ``u`` and ``q`` or ``v``; a row is truncated or not a number; a value is NaN or
        infinite; time is not strictly increasing; fewer than :data:`MIN_SAMPLES` rows.
    """
    p = Path(path)
    try:
        st = p.stat()
    except OSError as exc:
        raise TraceError(f"trace {str(p)!r} cannot be read: {exc.strerror or exc}; give the path "
                         "of a CSV file with columns t, u and q and/or v") from None
    if not stat.S_ISREG(st.st_mode):
        raise TraceError(f"trace {str(p)!r} is not a regular file; give the path of a CSV file")
    if st.st_size > MAX_TRACE_BYTES:
        raise TraceError(f"trace {str(p)!r} has {st.st_size} bytes, more than the {MAX_TRACE_BYTES} "
                         "a trace may have; decimate it")
    try:
        text = p.read_bytes().decode("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise TraceError(f"trace {str(p)!r} is not readable UTF-8 text ({exc})") from None
    return parse_trace(text, str(p))


def parse_trace(text: str, name: str = "trace") -> MeasuredTrace:
    """:func:`read_trace` of CSV ``text`` (``name`` is used in the messages)."""
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise TraceError(f"{name!r} is empty; it needs a header line t,u,q (or v) and one row per sample")
    rows = list(csv.reader(io.StringIO("\n".join(lines))))
    header = [h.strip() for h in rows[0]]
    for col in ("t", "u"):
        if col not in header:
            raise TraceError(f"{name!r} has no column {col!r} (header: {','.join(header)}); it needs "
                             "t, u and at least one of q, v")
    if "q" not in header and "v" not in header:
        raise TraceError(f"{name!r} has neither a q nor a v column (header: {','.join(header)}); "
                         "give the position q, the velocity v, or both")
    idx = {h: header.index(h) for h in ("t", "u", "q", "v") if h in header}
    data = {h: [] for h in idx}
    for n, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise TraceError(f"{name!r} line {n} has {len(row)} fields, the header {len(header)} "
                             "(a truncated or malformed row)")
        for h, i in idx.items():
            try:
                x = float(row[i])
            except ValueError:
                raise TraceError(f"{name!r} line {n}: {h} = {row[i]!r} is not a number") from None
            if not math.isfinite(x):
                raise TraceError(f"{name!r} line {n}: {h} = {row[i]!r} is not finite; remove or "
                                 "repair the sample (NaN and infinity cannot be fitted)")
            data[h].append(x)
    t = np.asarray(data["t"], dtype=float)
    if len(t) < MIN_SAMPLES:
        raise TraceError(f"{name!r} has {len(t)} samples; identification needs at least {MIN_SAMPLES}")
    dt = np.diff(t)
    if np.any(dt <= 0):
        k = int(np.argmax(dt <= 0))
        raise TraceError(f"{name!r}: time is not strictly increasing at line {k + 3} "
                         f"(t = {t[k + 1]!r} after {t[k]!r})")
    arr = {h: np.asarray(v, dtype=float) for h, v in data.items()}
    return MeasuredTrace(t=t, u=arr["u"], q=arr.get("q"), v=arr.get("v"))
