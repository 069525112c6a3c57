"""The control trace of a run: per control tick the active guidance, the navigation the loop used and
the truth at that instant (for timeseries columns, plots and the path-following figures)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from bulletrov.arrays import GrowingArray
from bulletrov.observer import Observer

if TYPE_CHECKING:
    from bulletrov.observer import VehicleView

#: columns of :attr:`ControlTrace.log` after t (the guidance the thrusters' module follows; nan under DP)
GUIDANCE_COLUMNS = ["heading_desired", "depth_desired", "speed_desired", "waypoint_index", "cross_track_error"]


class ControlTrace(Observer):
    """Records at every control tick the guidance (:attr:`log`), the true pose (:attr:`truth`), the
    estimate the loop navigated by (:attr:`nav`), and the path."""

    def __init__(self) -> None:
        self._log = GrowingArray(6)
        self._truth = GrowingArray(5)
        self._nav = GrowingArray(4)
        self.path: np.ndarray | None = None
        self.latest: np.ndarray = np.full(5, math.nan)  #: the guidance columns of the newest tick
        self.last_truth: np.ndarray = np.full(5, math.nan)  #: t, north, east, down, yaw at the newest tick

    def on_start(self, sim: "VehicleView") -> None:
        self.__init__()  # type: ignore[misc]

    def on_tick(self, sim: "VehicleView", t: float) -> None:
        control = sim.control
        if control is None:
            return
        g = control.active_guidance()
        if g is None:
            row = (t, math.nan, math.nan, math.nan, math.nan, math.nan)
        else:
            speed = control.desired_speed()
            row = (t, g.heading, g.depth, g.speed if speed is None else speed, float(g.index), g.cross_track)
        self._log.append(row)
        self.latest = np.array(row[1:])
        truth = sim.bus.value("nav/truth")  # published by this tick
        self.last_truth = np.array([t, truth.p_ned[0], truth.p_ned[1], truth.p_ned[2], truth.euler[2]], dtype=float)
        self._truth.append(self.last_truth)
        nav = control.navigation()
        if nav is not None:
            self._nav.append((t, float(nav.p_ned[0]), float(nav.p_ned[1]), float(nav.p_ned[2])))
        if self.path is None:
            self.path = control.active_path()

    @property
    def log(self) -> np.ndarray:
        """(ticks, 6): t, heading_desired, depth_desired, speed_desired, waypoint_index, cross_track_error."""
        return self._log.array()

    @property
    def truth(self) -> np.ndarray:
        """(ticks, 5): t, true north, east, down [m], true yaw [rad] at each tick."""
        return self._truth.array()

    @property
    def nav(self) -> np.ndarray:
        """(ticks, 4): t, north, east, down of the estimate the loop navigated by (empty on the truth)."""
        return self._nav.array()
