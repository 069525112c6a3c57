"""Observers: what receives a run while it goes (recorders, plots, a live view, a ROS bridge, yours).

An observer implements any of the hooks below; the simulation calls only the hooks a class
overrides. Every hook gets the :class:`~bulletrov.simulation.Simulation` (or what it says), so an
observer may read anything public of it (``sim.t``, ``sim.state``, ``sim.bus``, ``sim.scenario``).

==============  ===========================================================================
on_start        the first step of a run (or of a run after ``reset()``) is about to be taken
on_rows         a block of consecutive samples, one per physics step (:class:`Rows`)
on_tick         the control modules have stepped (the bus holds their outputs)
on_sensor       a sensor delivered a measurement (its CSV row: t, measured, valid, true)
on_frame        a camera took an image (t, RGB, range)
on_contacts     contact points of the steps just taken
on_current      the current changed (varying currents, per update period)
on_end          the run ended (:class:`RunEnd`: ok, error, interrupted, reset)
==============  ===========================================================================

``on_rows`` is how an observer sees every step: ``rows.data[i]`` is the sample at the start of step
``rows.k0 + i`` (laid out as :class:`bulletrov.sample.SampleLayout` says); the array is reused after
the call, so copy what you keep.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from bulletrov.sensors.base import Sensor
    from bulletrov.simulation import Simulation

HOOKS = ("on_start", "on_rows", "on_tick", "on_sensor", "on_frame", "on_contacts", "on_current", "on_end")


@dataclass(frozen=True)
class Rows:
    """Samples of consecutive physics steps: ``data[i]`` is the sample at the start of step ``k0 + i``."""

    k0: int
    dt: float
    data: np.ndarray  #: (m, layout.size); valid during the call only

    def __len__(self) -> int:
        return self.data.shape[0]

    @property
    def steps(self) -> np.ndarray:
        return np.arange(self.k0, self.k0 + self.data.shape[0])

    @property
    def times(self) -> np.ndarray:
        """Simulated time of each sample [s] (step index times dt, as the CSV writes it)."""
        return self.steps * self.dt

    def every(self, stride: int) -> tuple[np.ndarray, np.ndarray]:
        """(steps, rows) of the samples whose step is a multiple of ``stride`` (rows: a view for 1)."""
        if stride == 1:
            return self.steps, self.data
        first = (-self.k0) % stride
        idx = np.arange(first, self.data.shape[0], stride)
        return self.k0 + idx, self.data[idx]


@dataclass(frozen=True)
class RunEnd:
    """How a run ended."""

    status: str  #: ok | error | interrupted | reset
    steps: int  #: physics steps taken
    t: float  #: simulated time reached [s]
    wall_time: float  #: seconds spent stepping
    error: str | None = None
    error_is_config: bool = False  #: the stop was bad input (a module broke its contract)
    max_lag: float | None = None  #: with real-time pacing: the largest lag behind the wall clock [s]
    #: of :attr:`wall_time`, the seconds numba spent compiling or loading kernels (a first run's modules)
    compile_time: float = 0.0

    @property
    def real_time_factor(self) -> float | None:
        """Simulated time over the wall time spent stepping (None when no time was spent)."""
        return self.t / self.wall_time if self.wall_time > 0 else None


class Observer:
    """Base class of observers; every hook does nothing unless overridden (see the module docstring)."""

    def on_start(self, sim: "Simulation") -> None:
        """The run starts: open files, subscribe to bus topics."""

    def on_rows(self, sim: "Simulation", rows: Rows) -> None:
        """Samples of the steps just taken."""

    def on_tick(self, sim: "Simulation", t: float) -> None:
        """The control modules stepped at simulated time t [s]."""

    def on_sensor(self, sim: "Simulation", sensor: "Sensor", row: list[float]) -> None:
        """``sensor`` delivered a measurement; ``row`` is its CSV row (``sensor.header()``)."""

    def on_frame(self, sim: "Simulation", sensor: "Sensor", frame: tuple[float, np.ndarray, np.ndarray]) -> None:
        """A camera ``sensor`` took an image: (t [s], RGB uint8 (h, w, 3), range [m] (h, w))."""

    def on_contacts(self, sim: "Simulation", contacts: list[tuple[float, str, float, float, float, float]]) -> None:
        """(t, other body, contact point NED [m] on it, normal force [N]) per contact point."""

    def on_current(self, sim: "Simulation", t: float, current_ned: np.ndarray) -> None:
        """The current [m/s NED] in force from time t on."""

    def on_end(self, sim: "Simulation", end: RunEnd) -> None:
        """The run ended: finish files (also after an error or an interrupt)."""


def overrides(obs: Any, hook: str) -> bool:
    """Whether ``obs`` implements ``hook`` (so the loop need not call a no-op)."""
    fn = getattr(type(obs), hook, None)
    return fn is not None and fn is not getattr(Observer, hook, None)
