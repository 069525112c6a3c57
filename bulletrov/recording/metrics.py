"""Path-following figures of a control run, for ``summary.json`` and benchmarks, kept while the run goes.

The run counts until the vehicle is closest to the last waypoint after the guidance first steered
towards it (a closed path is not cut short). The track is compared with the path every
``SAMPLE_PERIOD``; depth, heading and cross-track errors at the control ticks, against the truth.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from bulletrov.arrays import GrowingArray
from bulletrov.control.paths import distance_to_path
from bulletrov.trace import ControlTrace
from bulletrov.frames import wrap_angle
from bulletrov.observer import Observer, Rows

if TYPE_CHECKING:
    from bulletrov.observer import VehicleView

SAMPLE_PERIOD = 0.1  #: [s] the track is compared with the path at this period (or the rows' own)


class PathFollowing:
    """Path-following figures (:meth:`figures`) accumulated block by block (a row per ``SAMPLE_PERIOD``)."""

    def __init__(self, row_dt: float) -> None:
        self.row_dt = float(row_dt)
        self.every = max(1, int(round(SAMPLE_PERIOD / self.row_dt)))  #: rows between compared samples
        self.path: np.ndarray | None = None
        self.t_last = math.inf  #: first tick steering towards the last waypoint
        self._sampled = GrowingArray(3)  # row index, north, east
        self._ticks = GrowingArray(4)  # t, |cross-track|, depth error, heading error (ticks with guidance)
        self._rows = 0
        self._best = (math.inf, 0.0, -1)  # closest to the last waypoint after t_last: (reach, t, row)
        self._final = (math.nan, math.nan, 0.0, -1)  # north, east, t, row of the newest row
        self.reached = False

    def set_path(self, path: np.ndarray) -> None:
        self.path = np.asarray(path, dtype=float)

    def tick(self, t: float, guidance: np.ndarray, true_down: float, true_yaw: float) -> None:
        """``guidance``: heading_d, depth_d, speed_d, waypoint index, cross-track (nan without guidance)."""
        heading, depth, _, index, cross = guidance
        if self.path is not None and index >= len(self.path) - 1 and not self.reached:
            self.reached = True
            self.t_last = t
        if math.isfinite(heading):
            err = wrap_angle(true_yaw - heading)
            self._ticks.append((t, abs(cross), true_down - depth, err))

    def rows(self, times: np.ndarray, north: np.ndarray, east: np.ndarray) -> None:
        """Consecutive output rows (time [s], CO north, east [m])."""
        n = len(times)
        if n == 0:
            return
        idx = np.arange(self._rows, self._rows + n)
        keep = idx % self.every == 0
        if keep.any():
            self._sampled.extend(np.column_stack([idx[keep], north[keep], east[keep]]))
        if self.path is not None:
            after = times >= self.t_last
            if after.any():
                goal = self.path[-1, 0:2]
                reach = np.hypot(north[after] - goal[0], east[after] - goal[1])
                j = int(np.argmin(reach))
                if reach[j] < self._best[0]:
                    self._best = (float(reach[j]), float(times[after][j]), int(idx[after][j]))
        self._final = (float(north[-1]), float(east[-1]), float(times[-1]), int(idx[-1]))
        self._rows += n

    def figures(self) -> dict[str, Any]:
        """RMS / largest distance to the path [m], mean |cross-track| [m], RMS depth and heading errors [m,
        deg], the closest approach to the last waypoint [m] and when [s], whether it reached the last leg."""
        assert self.path is not None
        if self._best[2] >= 0:
            closest, t_end, end = self._best
        else:  # never on the last leg: the whole run counts
            north, east, t_end, end = self._final
            goal = self.path[-1, 0:2]
            closest = float(np.hypot(north - goal[0], east - goal[1]))
        s = self._sampled.array()
        s = s[s[:, 0] <= end]
        d = np.concatenate([distance_to_path(s[i:i + 2000, 1:3], self.path[:, 0:2]) for i in range(0, len(s), 2000)]
                           ) if len(s) else np.zeros(0)
        ticks = self._ticks.array()
        ticks = ticks[ticks[:, 0] <= t_end]

        def rms(x: np.ndarray) -> float | None:
            return float(np.sqrt(np.mean(x**2))) if len(x) else None

        head = rms(ticks[:, 3])
        return {
            "rms_distance_to_path": rms(d),
            "max_distance_to_path": float(d.max()) if len(d) else None,
            "mean_abs_cross_track": float(np.mean(ticks[:, 1])) if len(ticks) else None,
            "rms_depth_error": rms(ticks[:, 2]),
            "rms_heading_error_deg": None if head is None else math.degrees(head),
            "reached_last_leg": self.reached,
            "closest_to_last_waypoint": float(closest),
            "time_at_closest": float(t_end),
        }


def navigation_error(times: np.ndarray, track_ned: np.ndarray, nav_log: np.ndarray) -> dict[str, float]:
    """RMS / largest horizontal and RMS vertical error [m] of ``nav_log`` (t, north, east, down) against the track."""
    truth = np.column_stack([np.interp(nav_log[:, 0], times, track_ned[:, i]) for i in range(3)])
    err = nav_log[:, 1:4] - truth
    horizontal = np.hypot(err[:, 0], err[:, 1])
    return {"rms_navigation_error_horizontal": float(np.sqrt(np.mean(horizontal**2))),
            "max_navigation_error_horizontal": float(horizontal.max()),
            "rms_navigation_error_depth": float(np.sqrt(np.mean(err[:, 2] ** 2)))}


class ControlFigures(Observer):
    """The ``control`` entry of summary.json, kept while the run goes (after the run's ControlTrace)."""

    def __init__(self, trace: ControlTrace) -> None:
        self.trace = trace

    def on_start(self, sim: "VehicleView") -> None:
        self.acc = PathFollowing(sim.stride * sim.dt)
        self._stride = sim.stride
        self._rows_seen = 0

    def on_tick(self, sim: "VehicleView", t: float) -> None:
        if self.acc.path is None and self.trace.path is not None:
            self.acc.set_path(self.trace.path)
        truth = self.trace.last_truth
        self.acc.tick(t, self.trace.latest, float(truth[3]), float(truth[4]))

    def on_rows(self, sim: "VehicleView", rows: Rows) -> None:
        steps, data = rows.every(self._stride)
        self.acc.rows(steps * rows.dt, data[:, 0], data[:, 1])
        self._rows_seen += len(steps)

    def summary(self, sim: "VehicleView") -> dict[str, Any]:
        control = sim.control
        out: dict[str, Any] = {"switches": [{"t": t, "what": what} for t, what in control.switch_log]} \
            if control is not None else {}
        if self.acc.path is not None and self._rows_seen > 1:
            out.update(self.acc.figures())
        nav = self.trace.nav
        if len(nav) and self._rows_seen > 1:
            truth = self.trace.truth
            out.update(navigation_error(truth[:, 0], truth[:, 1:4], nav))
        return out


def control_summary(result: Any) -> dict[str, Any] | None:
    """The ``control`` entry of summary.json for a run kept in memory (None without a control section)."""
    if result.control_log is None:
        return None
    out: dict[str, Any] = {"switches": [{"t": t, "what": what} for t, what in result.switches]}
    if result.path is not None and result.data.shape[0] > 1:
        acc = PathFollowing(float(result.times[1] - result.times[0]))
        acc.set_path(result.path)
        for row, truth in zip(result.control_log, result.control_truth):
            acc.tick(float(row[0]), row[1:6], float(truth[3]), float(truth[4]))
        acc.rows(result.times, result.data[:, 0], result.data[:, 1])
        out.update(acc.figures())
    if result.nav_log is not None and len(result.nav_log) and result.data.shape[0] > 1:
        truth = result.control_truth
        out.update(navigation_error(truth[:, 0], truth[:, 1:4], result.nav_log))
    return out
