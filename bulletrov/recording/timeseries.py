"""timeseries.csv: the contract columns first, then extras (DESIGN.md, Contracts), written while the
run goes."""

from __future__ import annotations

import time
from collections import deque
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from typing import TYPE_CHECKING, BinaryIO

import numpy as np

from bulletrov.trace import GUIDANCE_COLUMNS, ControlTrace
from bulletrov._jit import ahead
from bulletrov.frames import euler_from_quats
from bulletrov.observer import Observer, RunEnd, Rows
from bulletrov.recording.csvfast import format_block
from bulletrov.result import STATE_NAMES, RunResult
from bulletrov.sample import SampleLayout

if TYPE_CHECKING:
    from bulletrov.observer import VehicleView

WRENCH_COLUMNS = ["tau_X", "tau_Y", "tau_Z", "tau_K", "tau_M", "tau_N"]
QUAT_COLUMNS = ["q_w", "q_x", "q_y", "q_z"]
FLUSH_PERIOD = 0.5  #: [s] of wall time between flushes to disk (a killed run loses at most this much)


def header(n_thrusters: int, control: bool, command_name: str = "rpm") -> list[str]:
    """Columns of timeseries.csv: t, CO pose NED + zyx Euler [rad], body FRD velocities, rpm_1..N (or
    command_1..N), thrust_1..N [N], the external body wrench [N, N m], the quaternion (+ guidance)."""
    return (["t"] + STATE_NAMES + [f"{command_name}_{i + 1}" for i in range(n_thrusters)]
            + [f"thrust_{i + 1}" for i in range(n_thrusters)] + WRENCH_COLUMNS + QUAT_COLUMNS
            + (GUIDANCE_COLUMNS if control else []))


def table(times: np.ndarray, data: np.ndarray, layout: SampleLayout, guidance: np.ndarray | None = None
          ) -> np.ndarray:
    """The timeseries rows of sample rows ``data`` at ``times`` (``guidance``: (rows, 5) or None)."""
    cols = [times, data[:, layout.p_ned], euler_from_quats(np.ascontiguousarray(data[:, layout.q_ned_frd])),
            data[:, layout.nu], data[:, layout.rpm.start:layout.thrust.stop], data[:, layout.tau],
            data[:, layout.q_ned_frd]]
    if guidance is not None:
        cols.append(guidance)
    return np.column_stack(cols)


def hold(log: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Control-tick values (t in column 0) held until the next tick, at each row time."""
    idx = np.searchsorted(log[:, 0], times + 1e-9, side="right") - 1
    out = np.full((len(times), log.shape[1] - 1), np.nan)
    ok = idx >= 0
    out[ok] = log[idx[ok], 1:]
    return out


ahead(euler_from_quats, np.zeros((1, 4)))  # table()'s, compiled before the loop


class TimeseriesWriter(Observer):
    """Streams ``timeseries.csv`` (the guidance columns: the latest tick's, from ``trace``), formatted and
    written on a thread of its own block after block, flushed at least every :data:`FLUSH_PERIOD`."""

    #: blocks queued for the writer before the loop waits for it (a 1000-row block: 3 ms to write, 12 to step)
    MAX_QUEUED = 2

    def __init__(self, path: Path, trace: ControlTrace | None = None) -> None:
        self.path = Path(path)
        self.trace = trace
        self._f: BinaryIO | None = None
        self._writer: ThreadPoolExecutor | None = None
        self._queued: deque[Future[None]] = deque()
        self._failed = False
        self.rows = 0

    def on_start(self, sim: "VehicleView") -> None:
        self._stride = sim.stride
        self._layout = sim.layout
        self._control = sim.control is not None and self.trace is not None
        self._f = open(self.path, "wb")
        self._f.write((",".join(header(sim.layout.n_thrusters, self._control, sim.layout.command_name)) + "\n").encode())
        format_block(np.zeros((1, 1)))  # compile / load the writer before the run's clock starts
        self._last_flush = time.perf_counter()
        self._writer = ThreadPoolExecutor(max_workers=1, thread_name_prefix="bulletrov-timeseries")
        self._failed = False
        self.rows = 0

    def on_rows(self, sim: "VehicleView", rows: Rows) -> None:
        steps, data = rows.every(self._stride)
        if not len(steps):
            return
        guidance = None
        if self._control:
            latest = self.trace.latest  # type: ignore[union-attr]
            guidance = np.broadcast_to(latest, (len(steps), len(GUIDANCE_COLUMNS)))
        block = table(steps * rows.dt, data, self._layout, guidance)  # a copy: the rows' buffer is reused
        self.rows += len(steps)
        self._collect(self.MAX_QUEUED - 1)
        assert self._writer is not None
        self._queued.append(self._writer.submit(self._write, block))

    def _write(self, block: np.ndarray) -> None:
        assert self._f is not None
        if self._failed:  # a block failed: the file ends there, no later block after a gap
            return
        try:
            self._f.write(format_block(block))
        except BaseException:
            self._failed = True
            raise
        now = time.perf_counter()
        if now - self._last_flush >= FLUSH_PERIOD:
            self._f.flush()
            self._last_flush = now

    def _collect(self, keep: int) -> None:
        """Wait until at most ``keep`` blocks are queued; raise what a written block raised."""
        while self._queued and (len(self._queued) > keep or self._queued[0].done()):
            self._queued.popleft().result()

    def on_end(self, sim: "VehicleView", end: RunEnd) -> None:
        try:
            self._collect(0)
        finally:
            self._queued.clear()
            if self._writer is not None:
                self._writer.shutdown(wait=True)
                self._writer = None
            if self._f is not None:
                self._f.close()
                self._f = None


def write_timeseries(result: RunResult, path: Path) -> None:
    """timeseries.csv of a run kept in memory (the same bytes as the streaming writer)."""
    layout = result.layout
    guidance = hold(result.control_log, result.times) if result.control_log is not None else None
    with open(path, "wb") as f:
        f.write((",".join(header(layout.n_thrusters, guidance is not None, layout.command_name)) + "\n").encode())
        f.write(format_block(table(result.times, result.data, layout, guidance)))

