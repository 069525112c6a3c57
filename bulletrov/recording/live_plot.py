"""Live trajectory view while a run goes on (the thesis' wish, section 8.1): the north-east track over
the path and the depth, redrawn into a PNG at most once per ``period`` of wall time, replaced atomically
(an image viewer that reloads on change never shows half a file). Headless.
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from bulletrov.arrays import GrowingArray  # noqa: E402
from bulletrov.observer import Observer, RunEnd, Rows  # noqa: E402

if TYPE_CHECKING:
    from bulletrov.observer import VehicleView


class LiveView:
    """Redraws ``path`` (a PNG) from the rows logged so far."""

    def __init__(self, path: Path, period: float = 1.0, title: str = "") -> None:
        self.path = Path(path)
        self.period = float(period)
        self.title = title
        self.updates = 0
        self._last = -float("inf")
        self._fig, (self._ax, self._ax_d) = plt.subplots(1, 2, figsize=(10, 4.5),
                                                         gridspec_kw={"width_ratios": [1.6, 1]})
        self._path_line, = self._ax.plot([], [], "k--", lw=1, label="path")
        self._track, = self._ax.plot([], [], "C0", lw=1.5, label="vehicle")
        self._start, = self._ax.plot([], [], "C0o", ms=6, label="start")
        self._now, = self._ax.plot([], [], "C3X", ms=8, label="now")
        self._depth, = self._ax_d.plot([], [], "C0")
        self._ax.set_xlabel("east [m]")
        self._ax.set_ylabel("north [m]")
        self._ax.set_aspect("equal", adjustable="datalim")
        self._ax.grid(alpha=0.3)
        self._ax.legend(loc="best", fontsize=8)
        self._ax_d.set_xlabel("t [s]")
        self._ax_d.set_ylabel("depth [m]")
        self._ax_d.invert_yaxis()
        self._ax_d.grid(alpha=0.3)

    def due(self) -> bool:
        return time.perf_counter() - self._last >= self.period

    def update(self, times: np.ndarray, track_ned: np.ndarray, path_ned: np.ndarray | None = None,
               force: bool = False) -> None:
        """Redraw from the rows so far (``times`` [s], ``track_ned`` (rows, 3)) if the period has passed."""
        if not (force or self.due()) or len(times) == 0:
            return
        self._last = time.perf_counter()
        if path_ned is not None:
            self._path_line.set_data(path_ned[:, 1], path_ned[:, 0])
        self._track.set_data(track_ned[:, 1], track_ned[:, 0])
        self._start.set_data([track_ned[0, 1]], [track_ned[0, 0]])
        self._now.set_data([track_ned[-1, 1]], [track_ned[-1, 0]])
        self._depth.set_data(times, track_ned[:, 2])
        for ax in (self._ax, self._ax_d):
            ax.relim()
            ax.autoscale_view()
        self._fig.suptitle(f"{self.title}  t = {times[-1]:.1f} s", fontsize=10)
        tmp = self.path.with_name(self.path.name + ".tmp.png")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fig.savefig(tmp, dpi=80)
        os.replace(tmp, self.path)
        self.updates += 1

    def close(self) -> None:
        plt.close(self._fig)


class LiveObserver(Observer):
    """Feeds a :class:`LiveView` the track (at most ``max_points`` points) and the control system's path."""

    def __init__(self, view: LiveView, max_points: int = 5000) -> None:
        self.view = view
        self.max_points = max_points

    def on_start(self, sim: "VehicleView") -> None:
        self._track = GrowingArray(4)  # t, north, east, down
        self._stride = 1

    def on_rows(self, sim: "VehicleView", rows: Rows) -> None:
        steps, data = rows.every(self._stride)
        self._track.extend(np.column_stack([steps * rows.dt, data[:, 0:3]]))
        if len(self._track) > self.max_points:
            kept = self._track.array()[::2]
            self._track = GrowingArray(4)
            self._track.extend(kept)
            self._stride *= 2
        if self.view.due():
            self._draw(sim)

    def _draw(self, sim: "VehicleView", force: bool = False) -> None:
        track = self._track.array()
        path = None
        if sim.control is not None:
            path = sim.control.active_path()
        ok = np.isfinite(track[:, 1])
        self.view.update(track[ok, 0], track[ok, 1:4], path, force=force)

    def on_end(self, sim: "VehicleView", end: RunEnd) -> None:
        if len(self._track):
            self._draw(sim, force=True)
