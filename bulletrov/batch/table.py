"""``batch.csv`` (pure file logic): rows appended and flushed as runs finish, read back for ``--resume``.

Each finished run appends one row and flushes it, so a killed sweep keeps every row it finished (a
last line cut short is dropped on reading). A complete sweep's file is rewritten in run order, atomically.
"""

from __future__ import annotations

import csv
import io
import math
import os
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from bulletrov.batch.task import FIGURES, FINAL, ROW_COLUMNS

#: significant digits of the numbers in batch.csv
DIGITS = 6


def columns(varied: Iterable[str]) -> list[str]:
    """The header of a sweep's batch.csv: run index, key, the varied keys, seed, then a task's row."""
    return ["run", "key", *varied, "seed", *ROW_COLUMNS]


def _cell(value: Any) -> Any:
    if value is None:
        return ""
    return f"{value:.{DIGITS}g}" if isinstance(value, float) else value


class RowStream:
    """Append rows to a CSV file, one flush per row; the header only when the file is new or empty."""

    def __init__(self, path: Path, header: list[str]) -> None:
        self.path = Path(path)
        self.header = header
        new = not self.path.exists() or self.path.stat().st_size == 0
        self._f = open(self.path, "a", newline="")
        self._w = csv.DictWriter(self._f, fieldnames=header, extrasaction="ignore")
        if new:
            self._w.writeheader()
            self._f.flush()

    def append(self, row: dict[str, Any]) -> None:
        self._w.writerow({c: _cell(row.get(c)) for c in self.header})
        self._f.flush()

    def close(self) -> None:
        self._f.close()


def read_rows(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    """(header, rows) of a batch.csv; a last line cut short (no newline) is dropped from the file."""
    path = Path(path)
    data = path.read_bytes()
    cut = data.rfind(b"\n") + 1
    if cut < len(data):  # the writer was killed mid-line
        with open(path, "r+b") as f:
            f.truncate(cut)
        data = data[:cut]
    reader = csv.DictReader(io.StringIO(data.decode()))
    rows = list(reader)
    return list(reader.fieldnames or []), rows


def rewrite_in_order(path: Path, header: list[str], rows: list[dict[str, Any]]) -> None:
    """Replace the file by its rows sorted by run index (written aside, then renamed over it)."""
    tmp = Path(path).with_suffix(".csv.tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=header, extrasaction="ignore")
        w.writeheader()
        for r in sorted(rows, key=lambda r: int(r["run"])):
            w.writerow({c: _cell(r.get(c)) for c in header})
    os.replace(tmp, path)


def number(text: Any) -> float | None:
    """A cell as a finite float, else None."""
    try:
        x = float(text)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def figures_of(rows: list[dict[str, Any]]) -> list[str]:
    """The figures of merit the rows have: the path-following figures, else the final pose."""
    have = [f for f in FIGURES if any(number(r.get(f)) is not None for r in rows)]
    return have or [f for f in FINAL if any(number(r.get(f)) is not None for r in rows)]


def statistics(rows: list[dict[str, Any]], keys: Iterable[str] | None = None) -> dict[str, dict[str, float]]:
    """Count, mean, std, min, p05, median, p95 and max of each numeric figure over the runs that have it."""
    out = {}
    for key in keys if keys is not None else (*FIGURES, *FINAL, "real_time_factor"):
        vals = np.array([x for x in (number(r.get(key)) for r in rows) if x is not None])
        if len(vals):
            p05, med, p95 = np.percentile(vals, [5, 50, 95])
            out[key] = {"count": int(len(vals)), "mean": float(vals.mean()), "std": float(vals.std()),
                        "min": float(vals.min()), "p05": float(p05), "median": float(med), "p95": float(p95),
                        "max": float(vals.max())}
    return out
