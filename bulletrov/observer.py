"""Observers: what receives a run while it goes (recorders, plots, a live view, a ROS bridge, yours).

An observer implements any of the hooks of :class:`Observer`; the run calls only those a class
overrides. An observer of a vehicle gets that vehicle as a :class:`VehicleView` (``sim.t``,
``sim.state``, ``sim.bus``, ``sim.scenario``, ``sim.sensors``, ...: nothing to step or change the run
with); an observer of a run of several vehicles gets a :class:`RunView` and hears
:data:`bulletrov.world_run.WORLD_HOOKS`. ``on_rows`` sees every step: ``rows.data[i]`` is the sample at
the start of step ``rows.k0 + i`` (:class:`bulletrov.sample.SampleLayout`), reused after the call.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Mapping, Protocol

import numpy as np

if TYPE_CHECKING:
    from bulletrov.config import Scenario
    from bulletrov.control.bus import Bus, BusView
    from bulletrov.control.module import NavState
    from bulletrov.control.system import ControlSystem
    from bulletrov.current import CurrentModel
    from bulletrov.sample import SampleLayout
    from bulletrov.sensors.base import Sensor
    from bulletrov.vehicle import VehicleModel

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

    status: str  #: ok | error | interrupted | reset | ended (a driver's other side stopped: ArduSub SITL)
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


class ClockView(Protocol):
    """What every observer reads of the run's clock (a vehicle's and a run's views both have it)."""

    @property
    def engine_name(self) -> str: ...
    @property
    def dt(self) -> float: ...
    @property
    def seed(self) -> int: ...
    @property
    def k(self) -> int: ...
    @property
    def t(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def done(self) -> bool: ...
    @property
    def vehicle_names(self) -> tuple[str, ...]: ...  # every vehicle's (a vehicle's view: empty when alone)


class VehicleView(ClockView, Protocol):
    """What an observer of a vehicle reads (a :class:`~bulletrov.vehicle_run.VehicleRun` is one)."""

    @property
    def name(self) -> str: ...
    @property
    def scenario(self) -> "Scenario": ...
    @property
    def model(self) -> "VehicleModel": ...
    @property
    def layout(self) -> "SampleLayout": ...
    @property
    def stride(self) -> int: ...  # physics steps per output row (output.rate)
    @property
    def x0(self) -> np.ndarray: ...  # the initial 13-state (NED)
    @property
    def sensors(self) -> "list[Sensor]": ...
    @property
    def control(self) -> "ControlSystem | None": ...
    @property
    def bus(self) -> "Bus | BusView": ...
    @property
    def current(self) -> "CurrentModel": ...
    @property
    def output_dir(self) -> Path | None: ...
    @property
    def state(self) -> "NavState": ...


class RunView(ClockView, Protocol):
    """What an observer of a run of several vehicles reads (a :class:`~bulletrov.fleet.Fleet` is one)."""

    @property
    def label(self) -> Path | str: ...
    @property
    def vehicles(self) -> Mapping[str, VehicleView]: ...


def tell_end(hooks: list[Callable[..., None]], view: Any, end: RunEnd, errors: list[str]) -> None:
    """Every ``on_end`` hook hears ``end`` whatever another one does; the failures go to ``errors``."""
    for fn in hooks:
        try:
            fn(view, end)
        except KeyboardInterrupt:
            raise
        except Exception as e:  # noqa: BLE001
            errors.append(f"{type(fn.__self__).__name__}: {type(e).__name__}: {e}")


class Observer:
    """Base class of observers; every hook does nothing unless overridden (see the module docstring)."""

    def on_start(self, sim: "VehicleView") -> None:
        """The first step of a run (or of a run after ``reset()``) is about to be taken."""

    def on_rows(self, sim: "VehicleView", rows: Rows) -> None:
        """Samples of the steps just taken (copy what you keep)."""

    def on_tick(self, sim: "VehicleView", t: float) -> None:
        """The control modules stepped at simulated time t [s] (the bus holds their outputs)."""

    def on_sensor(self, sim: "VehicleView", sensor: "Sensor", row: list[float]) -> None:
        """``sensor`` delivered a measurement; ``row`` is its CSV row (``sensor.header()``)."""

    def on_frame(self, sim: "VehicleView", sensor: "Sensor", frame: tuple[float, np.ndarray, np.ndarray]) -> None:
        """A camera ``sensor`` took an image: (t [s], RGB uint8 (h, w, 3), range [m] (h, w))."""

    def on_contacts(self, sim: "VehicleView", contacts: list[tuple[float, str, float, float, float, float]]) -> None:
        """(t, other body, contact point NED [m] on it, normal force [N]) per contact point."""

    def on_current(self, sim: "VehicleView", t: float, current_ned: np.ndarray) -> None:
        """The current [m/s NED] in force from time t on (varying currents, per update period)."""

    def on_end(self, sim: "VehicleView", end: RunEnd) -> None:
        """The run ended (:class:`RunEnd`: ok, error, interrupted, reset, ended): finish files."""


def overrides(obs: Any, hook: str) -> bool:
    """Whether ``obs`` implements ``hook`` (so the loop need not call a no-op)."""
    fn = getattr(type(obs), hook, None)
    return fn is not None and fn is not getattr(Observer, hook, None)
