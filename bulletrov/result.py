"""What a run produced, in memory: :class:`RunResult`, and the observer that collects it."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from bulletrov.arrays import GrowingArray
from bulletrov.trace import ControlTrace
from bulletrov.frames import euler_from_quats
from bulletrov.observer import Observer, RunEnd, Rows
from bulletrov.sample import SampleLayout

if TYPE_CHECKING:
    from bulletrov.observer import VehicleView

STATE_NAMES = ["north", "east", "down", "roll", "pitch", "yaw", "u", "v", "w", "p", "q", "r"]


@dataclass
class RunResult:
    """The sampled rows (:class:`bulletrov.sample.SampleLayout`), how the run ended, what control produced."""

    engine: str
    columns: list[str]  #: sample columns (north, east, down, q_w.., u.., rpm_i, thrust_i, tau_*, accelerations)
    times: np.ndarray  #: (rows,) simulated time [s]
    data: np.ndarray  #: (rows, len(columns))
    steps: int  #: physics steps taken
    dt: float
    wall_time: float  #: seconds spent stepping
    n_thrusters: int
    status: str = "ok"  #: ok | error | interrupted
    error: str | None = None  #: set when the run stopped early
    error_is_config: bool = False  #: the stop was a configuration error (a module broke its contract)
    max_lag: float | None = None  #: with realtime pacing: largest lag behind the wall clock [s]
    #: contact points: (t, other body, north, east, down of the point on it, normal force)
    contacts: list[tuple[float, str, float, float, float, float]] = field(default_factory=list)
    control_log: np.ndarray | None = None  #: per tick: t + the guidance columns (None without control)
    control_truth: np.ndarray | None = None  #: per tick: t, true north, east, down, yaw
    nav_log: np.ndarray | None = None  #: per tick: t, north, east, down of the estimate the loop used
    path: np.ndarray | None = None  #: waypoints (n, 3) of the active path
    switches: list[tuple[float, str]] = field(default_factory=list)
    current: list[tuple[float, float, float, float]] = field(default_factory=list)  #: t, current NED per update
    #: per sensor: its delivered rows (columns ``Sensor.header()``: t, measured, valid, true)
    sensor_rows: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def layout(self) -> SampleLayout:
        first = self.columns[SampleLayout(self.n_thrusters).rpm.start] if self.n_thrusters else ""
        return SampleLayout(self.n_thrusters, first.rsplit("_", 1)[0] or "rpm")

    @property
    def simulated_time(self) -> float:
        return self.steps * self.dt

    @property
    def real_time_factor(self) -> float:
        return self.simulated_time / self.wall_time if self.wall_time > 0 else math.inf

    def column(self, name: str) -> np.ndarray:
        return self.data[:, self.columns.index(name)]

    def euler(self) -> np.ndarray:
        """(rows, 3) roll, pitch, yaw [rad] (zyx, FRD in NED); computed once (the plot helper needs no kernel)."""
        cached = self.__dict__.get("_euler")
        if cached is None or len(cached) != len(self.data):
            cached = euler_from_quats(np.ascontiguousarray(self.data[:, self.layout.q_ned_frd]))
            self.__dict__["_euler"] = cached
        return cached

    def final_state(self) -> dict[str, float]:
        return final_state(self.data[-1], self.layout)


def compare_results(a: RunResult, b: RunResult) -> tuple[np.ndarray, np.ndarray, dict[str, float]]:
    """(times, a - b per state of :data:`STATE_NAMES` (angles wrapped), largest |a - b| per state) of two runs."""
    rows = min(a.data.shape[0], b.data.shape[0])
    sa = np.column_stack([a.data[:rows, 0:3], a.euler()[:rows], a.data[:rows, 7:13]])
    sb = np.column_stack([b.data[:rows, 0:3], b.euler()[:rows], b.data[:rows, 7:13]])
    diff = sa - sb
    diff[:, 3:6] = (diff[:, 3:6] + np.pi) % (2 * np.pi) - np.pi
    worst = {n: float(np.max(np.abs(diff[:, i]))) for i, n in enumerate(STATE_NAMES)}
    return a.times[:rows], diff, worst


def final_state(row: np.ndarray, layout: SampleLayout) -> dict[str, float]:
    """{north, east, down, roll, pitch, yaw, u, ..., r} of one sample row."""
    eul = euler_from_quats(np.ascontiguousarray(row[layout.q_ned_frd]).reshape(1, 4))[0]
    vals = list(row[layout.p_ned]) + list(eul) + list(row[layout.nu])
    return {n: float(v) for n, v in zip(STATE_NAMES, vals)}


class ResultRecorder(Observer):
    """Keeps a run in memory as a :class:`RunResult` (every ``stride``-th row; beyond ``max_rows`` every other
    row dropped and the stride doubled); ``details=False`` keeps no contact points and sensor rows."""

    def __init__(self, stride: int | None = None, max_rows: int | None = None, details: bool = True,
                 trace: ControlTrace | None = None) -> None:
        self.stride = stride
        self.max_rows = max_rows
        self.details = details  #: keep contact points and sensor rows too
        self.result: RunResult | None = None
        self.trace = trace if trace is not None else ControlTrace()
        self._own_trace = trace is None

    def on_start(self, sim: "VehicleView") -> None:
        self._stride = self.stride or sim.stride
        self._rows = GrowingArray(sim.layout.size)
        self._times = GrowingArray(1)
        self._contacts: list[tuple[float, str, float, float, float, float]] = []
        self._current: list[tuple[float, float, float, float]] = []
        self._sensors = {s.name: GrowingArray(len(s.header())) for s in sim.sensors if s.has_rows} \
            if self.details else {}
        if self._own_trace:
            self.trace.on_start(sim)
        self.result = None

    def on_rows(self, sim: "VehicleView", rows: Rows) -> None:
        steps, data = rows.every(self._stride)
        self._rows.extend(data)
        self._times.extend(steps * rows.dt)
        if self.max_rows is not None and len(self._rows) > self.max_rows:
            keep = slice(0, None, 2)  # rows at multiples of the doubled stride (the first is at 0)
            rows_kept, times_kept = self._rows.array()[keep], self._times.array()[keep]
            self._rows, self._times = GrowingArray(rows_kept.shape[1]), GrowingArray(1)
            self._rows.extend(rows_kept)
            self._times.extend(times_kept)
            self._stride *= 2

    def on_tick(self, sim: "VehicleView", t: float) -> None:
        if self._own_trace:
            self.trace.on_tick(sim, t)

    def on_contacts(self, sim: "VehicleView", contacts: list[tuple[float, str, float, float, float, float]]) -> None:
        if self.details:
            self._contacts.extend(contacts)

    def on_sensor(self, sim: "VehicleView", sensor: Any, row: list[float]) -> None:
        rows = self._sensors.get(sensor.name)
        if rows is not None:
            rows.append(row)

    def on_current(self, sim: "VehicleView", t: float, current_ned: np.ndarray) -> None:
        self._current.append((t, float(current_ned[0]), float(current_ned[1]), float(current_ned[2])))

    def on_end(self, sim: "VehicleView", end: RunEnd) -> None:
        control = sim.control
        self.result = RunResult(
            engine=sim.engine_name, columns=sim.layout.columns, times=self._times.array()[:, 0],
            data=self._rows.array(), steps=end.steps, dt=sim.dt, wall_time=end.wall_time,
            n_thrusters=sim.layout.n_thrusters, status=end.status if end.status != "reset" else "ok",
            error=end.error, error_is_config=end.error_is_config, max_lag=end.max_lag,
            contacts=self._contacts, current=self._current,
            control_log=self.trace.log if control is not None else None,
            control_truth=self.trace.truth if control is not None else None,
            nav_log=self.trace.nav if control is not None else None,
            path=self.trace.path, switches=list(control.switch_log) if control is not None else [],
            sensor_rows={name: rows.array() for name, rows in self._sensors.items()})


def empty_result(sim: "VehicleView", end: RunEnd) -> RunResult:
    """A RunResult without rows (a run that kept nothing in memory)."""
    return RunResult(engine=sim.engine_name, columns=sim.layout.columns, times=np.zeros(0),
                     data=np.zeros((0, sim.layout.size)), steps=end.steps, dt=sim.dt, wall_time=end.wall_time,
                     n_thrusters=sim.layout.n_thrusters, status=end.status, error=end.error,
                     error_is_config=end.error_is_config, max_lag=end.max_lag)
