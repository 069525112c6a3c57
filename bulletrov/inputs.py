"""Open-loop inputs: constant RPM / body wrench and a time schedule of either (piecewise constant)."""

from __future__ import annotations

import bisect

import numpy as np

from bulletrov.config import InputsConfig


class InputSchedule:
    """Piecewise-constant RPM command (N) and body wrench (6, FRD at the CO) over simulated time.

    A schedule entry takes effect at the first physics step whose start time is >= its ``t`` and keeps
    its values until the next entry sets them again; keys an entry leaves out keep their previous value.
    :meth:`set` adds an entry while the simulation runs (the step API's ``set_rpm`` / ``set_wrench``).
    """

    def __init__(self, cfg: InputsConfig, n_thrusters: int, dt: float) -> None:
        self.n_thrusters = n_thrusters
        rpm = np.array(cfg.rpm if cfg.rpm is not None else [0.0] * n_thrusters, dtype=float)
        wrench = np.array(cfg.wrench_body if cfg.wrench_body is not None else [0.0] * 6, dtype=float)
        #: step -> (rpm or None, wrench or None): what each entry sets
        self._entries: dict[int, tuple[np.ndarray | None, np.ndarray | None]] = {0: (rpm, wrench)}
        for e in cfg.schedule:
            self._merge(int(np.ceil(e.t / dt - 1e-9)), None if e.rpm is None else np.array(e.rpm, dtype=float),
                        None if e.wrench_body is None else np.array(e.wrench_body, dtype=float))
        self._resolve()

    def _merge(self, step: int, rpm: np.ndarray | None, wrench: np.ndarray | None) -> None:
        old_rpm, old_wrench = self._entries.get(step, (None, None))
        self._entries[step] = (old_rpm if rpm is None else np.array(rpm, dtype=float),
                               old_wrench if wrench is None else np.array(wrench, dtype=float))

    def set(self, step: int, rpm: np.ndarray | None = None, wrench: np.ndarray | None = None) -> None:
        """From physics step ``step`` on, ``rpm`` and/or ``wrench`` (None: keep the value in force).

        At or after the last entry (a command while the simulation runs, past its schedule) this takes
        constant time and forgets the segments before ``step``, which the simulation has passed."""
        if step >= self._starts[-1]:
            _, r, w = self._segments[-1]
            if rpm is not None:
                r = np.array(rpm, dtype=float)
            if wrench is not None:
                w = np.array(wrench, dtype=float)
            self._entries = {step: (r, w)}
            self._segments, self._starts = [(step, r, w)], [step]
            return
        self._merge(step, rpm, wrench)
        self._resolve()

    def live_rpm(self, step: int) -> np.ndarray:
        """The RPM from physics step ``step`` on, whatever the schedule sets later (its wrench holds), as an
        array the caller writes in place before the steps it commands: a driver that commands every
        frame (the SITL bridge) without a schedule entry each time. Starts at the RPM in force at
        ``step``; a later :meth:`set` of the RPM ends it (the array then drives nothing)."""
        live = np.array(self.at_step(step)[0], dtype=float)
        entries = {s: (None, w) if s > step else (r, w) for s, (r, w) in self._entries.items()}
        entries[step] = (live, entries.get(step, (None, None))[1])
        self._entries = entries
        self._resolve()
        return live

    def _resolve(self) -> None:
        segs: list[tuple[int, np.ndarray, np.ndarray]] = []
        rpm = wrench = None
        for step in sorted(self._entries):
            r, w = self._entries[step]
            rpm = r if r is not None else rpm
            wrench = w if w is not None else wrench
            segs.append((step, rpm, wrench))  # type: ignore[arg-type]
        self._segments = segs
        self._starts = [s[0] for s in segs]

    @property
    def segments(self) -> list[tuple[int, np.ndarray, np.ndarray]]:
        """(first step, rpm, wrench) per constant segment, in order."""
        return list(self._segments)

    def at_step(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """(rpm, wrench) in force during physics step k."""
        seg = self._segments[bisect.bisect_right(self._starts, k) - 1]
        return seg[1], seg[2]

    def steps_to_change(self, k: int) -> int:
        """Steps from k to the next step at which the inputs change (a large number when never)."""
        i = bisect.bisect_right(self._starts, k)
        return self._starts[i] - k if i < len(self._starts) else 1 << 60
