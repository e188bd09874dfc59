"""The sweep's table: CSV rows appended as whole, fsynced lines (the journal), the sidecar
metadata that says which sweep made it, and the final table rewritten sorted and atomically.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from symdesign.fileio import FILE_MODE, atomic_open, write_text
from symdesign.sweep.spec import SweepError

__all__ = ["read_table"]


# --------------------------------------------------------------------------- table I/O

def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _line(row: Sequence[Any]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow([_cell(v) for v in row])
    return buf.getvalue()


def _parse(fields: list[str], cols: Sequence[str], where: str = "") -> tuple:
    """One table row from its text fields; :class:`SweepError` naming the cell if one is not
    the number its column holds."""
    out: list[Any] = []
    for name, text in zip(cols, fields):
        try:
            if name == "error":
                out.append(text)
            elif name in ("sample", "meets_specs", "events"):
                out.append(None if text == "" and name != "sample" else int(text))
            else:
                out.append(None if text == "" else float(text))
        except ValueError:
            kind = "a whole number" if name in ("sample", "meets_specs", "events") else "a number"
            raise SweepError(f"{where}column {name!r} holds {text[:40]!r}, not {kind}: the table is "
                             "corrupt; delete it and its sidecar to start the sweep again") from None
    return tuple(out)


def _read_journal(path: Path, cols: Sequence[str], *, repair: bool = True) -> list[tuple]:
    """The rows of a CSV journal; a half-written last line is dropped (and, with ``repair``,
    cut off the file, which the sweep then appends to: never through a link)."""
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        cut = data.rfind(b"\n") + 1
        if repair:
            with open(path, "r+b", opener=lambda p, flags: os.open(p, flags | os.O_NOFOLLOW)) as fh:
                fh.truncate(cut)
                fh.flush()
                os.fsync(fh.fileno())
        data = data[:cut]
    try:
        lines = data.decode("utf-8").splitlines()
    except UnicodeDecodeError as exc:
        raise SweepError(f"{str(path)!r} is not UTF-8 text (byte {exc.start}): the table is corrupt; "
                         "delete it and its sidecar to start the sweep again") from None
    header = _line(cols).rstrip("\n")
    if not lines:
        return []
    if lines[0] != header:
        raise SweepError(f"{str(path)!r} has the header {lines[0]!r}, not this sweep's {header!r}; "
                         "choose another --out or delete it")
    rows = []
    for n, fields in enumerate(csv.reader(lines[1:]), start=2):
        if len(fields) != len(cols):
            raise SweepError(f"{str(path)!r} line {n} has {len(fields)} fields, not {len(cols)}: the "
                             "table is corrupt; delete it to start the sweep again")
        rows.append(_parse(fields, cols, f"{str(path)!r} line {n}: "))
    return rows


def read_table(path: str | os.PathLike[str]) -> tuple[tuple[str, ...], list[tuple]]:
    """``(columns, rows)`` of a finished sweep table (CSV or Parquet) and its sidecar."""
    p = Path(path)
    meta = _read_meta(p)
    if meta is None:
        raise SweepError(f"{str(p)!r} has no sidecar {str(_meta_path(p))!r}; it is not a sweep table")
    cols = tuple(meta["columns"])
    if p.suffix == ".parquet":
        df = _pandas_parquet().read_parquet(p)
        rows = [_from_frame(r, cols) for r in df.itertuples(index=False, name=None)]
    else:
        rows = _read_journal(p, cols, repair=False)          # reading never changes the table
    return cols, rows


def _from_frame(values: tuple, cols: Sequence[str]) -> tuple:
    out: list[Any] = []
    for name, v in zip(cols, values):
        if name == "error":
            out.append(str(v))
        elif name in ("sample", "meets_specs", "events"):
            out.append(None if v is None or (isinstance(v, float) and math.isnan(v)) else int(v))
        else:
            out.append(None if v is None or math.isnan(v) else float(v))
    return tuple(out)


def _pandas_parquet():
    try:
        import pandas as pd
        import pyarrow  # noqa: F401
    except ImportError:
        raise SweepError("a .parquet table needs pandas and pyarrow (pip install pandas pyarrow); "
                         "or write CSV with --out FILE.csv") from None
    return pd


def _meta_path(out: Path) -> Path:
    return out.with_name(out.name + ".meta.json")


def _journal_path(out: Path) -> Path:
    return out if out.suffix != ".parquet" else out.with_name(out.name + ".partial.csv")


def _read_meta(out: Path) -> dict[str, Any] | None:
    p = _meta_path(out)
    if not p.is_file():
        return None
    try:
        meta = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise SweepError(f"cannot read the sweep metadata {str(p)!r}: {exc}; delete it and the "
                         "table to start again") from None
    if not isinstance(meta, dict) or not isinstance(meta.get("columns"), list):
        raise SweepError(f"the sweep metadata {str(p)!r} is not an object with the table's columns; "
                         "delete it and the table to start again")
    return meta


def _write_text_atomic(path: Path, text: str) -> None:
    write_text(path, text, what="sweep file")


def _write_meta(out: Path, meta: dict[str, Any], *, complete: bool) -> None:
    _write_text_atomic(_meta_path(out), json.dumps({**meta, "complete": complete}, indent=1,
                                                   sort_keys=True) + "\n")


def _write_final(out: Path, cols: Sequence[str], rows: list[tuple]) -> None:
    if out.suffix == ".parquet":
        pd = _pandas_parquet()
        frame = pd.DataFrame([[(np.nan if v is None else v) if c != "error" else v
                               for c, v in zip(cols, r)] for r in rows], columns=list(cols))
        with atomic_open(out, what="table") as fh:
            frame.to_parquet(fh, index=False)
    else:
        _write_text_atomic(out, "".join(_line(r) for r in [tuple(cols), *rows]))


class _Journal:
    """Appends whole lines, flushed and fsynced, so an interruption loses at most a chunk."""

    def __init__(self, path: Path, cols: Sequence[str], fresh: bool):
        # Never through a link nor into a FIFO or device (checked before, and O_NOFOLLOW here).
        self._fh = open(path, "w" if fresh else "a", encoding="utf-8", newline="",
                        opener=lambda p, flags: os.open(p, flags | os.O_NOFOLLOW | os.O_CLOEXEC, FILE_MODE))
        if fresh:
            self.append([tuple(cols)])

    def append(self, rows: Iterable[Sequence[Any]]) -> None:
        self._fh.write("".join(_line(r) for r in rows))
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def close(self) -> None:
        self._fh.close()
