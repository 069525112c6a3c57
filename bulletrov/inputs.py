"""Open-loop inputs: constant RPM / body wrench and a time schedule of either (piecewise constant)."""

from __future__ import annotations

import numpy as np

from bulletrov.config import InputsConfig


class InputSchedule:
    """Piecewise-constant RPM command (N) and body wrench (6, FRD at the CO) over simulated time.

    A schedule entry takes effect at the first physics step whose start time is >= its ``t`` and keeps
    its values until the next entry sets them again; keys an entry leaves out keep their previous value.
    """

    def __init__(self, cfg: InputsConfig, n_thrusters: int, dt: float) -> None:
        rpm = np.array(cfg.rpm if cfg.rpm is not None else [0.0] * n_thrusters, dtype=float)
        wrench = np.array(cfg.wrench_body if cfg.wrench_body is not None else [0.0] * 6, dtype=float)
        self._segments: list[tuple[int, np.ndarray, np.ndarray]] = [(0, rpm, wrench)]
        for e in cfg.schedule:
            step = int(np.ceil(e.t / dt - 1e-9))
            rpm = np.array(e.rpm, dtype=float) if e.rpm is not None else rpm
            wrench = np.array(e.wrench_body, dtype=float) if e.wrench_body is not None else wrench
            if step <= self._segments[-1][0]:
                self._segments[-1] = (self._segments[-1][0], rpm, wrench)
            else:
                self._segments.append((step, rpm, wrench))

    @property
    def segments(self) -> list[tuple[int, np.ndarray, np.ndarray]]:
        """(first step, rpm, wrench) per constant segment, in order."""
        return list(self._segments)

    def at_step(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """(rpm, wrench) in force during physics step k."""
        cur = self._segments[0]
        for seg in self._segments:
            if seg[0] > k:
                break
            cur = seg
        return cur[1], cur[2]
