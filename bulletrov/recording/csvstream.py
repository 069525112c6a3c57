"""A CSV file written while the run goes: rows buffered and written in blocks, flushed to disk at least
every half second of wall time, so a killed run keeps all but its last moments."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Sequence

import numpy as np

from bulletrov.recording.csvfast import format_block

FLUSH_PERIOD = 0.5  #: [s] of wall time between writes to disk


class CsvStream:
    """Numeric rows (``%.10g``) under a header line."""

    def __init__(self, path: Path, header: Sequence[str]) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._f = open(self.path, "wb")
        self._f.write((",".join(header) + "\n").encode())
        self._width = len(header)
        self._pending: list[Sequence[float]] = []
        self._last = time.perf_counter()
        self.rows = 0

    def append(self, row: Sequence[float]) -> None:
        self._pending.append(row)
        self.rows += 1
        if len(self._pending) >= 4096 or time.perf_counter() - self._last >= FLUSH_PERIOD:
            self.flush()

    def flush(self) -> None:
        if self._pending:
            self._f.write(format_block(np.array(self._pending, dtype=float).reshape(-1, self._width)))
            self._pending.clear()
        self._f.flush()
        self._last = time.perf_counter()

    def close(self) -> None:
        if not self._f.closed:
            self.flush()
            self._f.close()
