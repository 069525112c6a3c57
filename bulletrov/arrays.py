"""A growing 2-D float array (rows appended in chunks, never preallocated for a whole run)."""

from __future__ import annotations

import numpy as np


class GrowingArray:
    """Rows of ``width`` floats appended one at a time or in blocks; :meth:`array` joins them."""

    CHUNK = 4096

    def __init__(self, width: int) -> None:
        self.width = int(width)
        self._chunks: list[np.ndarray] = []
        self._buf = np.empty((self.CHUNK, self.width))
        self._n = 0  # rows used in _buf
        self._rows = 0

    def __len__(self) -> int:
        return self._rows

    def append(self, row: object) -> None:
        if self._n == self._buf.shape[0]:
            self._chunks.append(self._buf)
            self._buf = np.empty((self.CHUNK, self.width))
            self._n = 0
        self._buf[self._n] = row
        self._n += 1
        self._rows += 1

    def extend(self, block: np.ndarray) -> None:
        block = np.asarray(block, dtype=float).reshape(-1, self.width)
        if self._n + block.shape[0] <= self._buf.shape[0]:  # fits: copy into the open chunk
            self._buf[self._n:self._n + block.shape[0]] = block
            self._n += block.shape[0]
            self._rows += block.shape[0]
            return
        if self._n:
            self._chunks.append(self._buf[:self._n].copy())
            self._n = 0
        self._chunks.append(block.copy())
        self._rows += block.shape[0]

    def array(self) -> np.ndarray:
        """All rows, (len, width)."""
        parts = self._chunks + ([self._buf[:self._n]] if self._n else [])
        if not parts:
            return np.empty((0, self.width))
        out = np.concatenate(parts) if len(parts) > 1 else parts[0].copy()
        self._chunks, self._buf, self._n = [out], np.empty((self.CHUNK, self.width)), 0
        return out.copy()
