"""Module base class: a block with declared input and output ports, parameters and a step function.

Like a Drake LeafSystem: state lives in the module, wiring is by topic name from the scenario, and a
module is testable without the simulator by calling :meth:`Module.step` with fixed inputs.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from pydantic import BaseModel

from bulletrov.frames import euler_from_quat
from bulletrov.vehicle import VehicleModel


@dataclass(frozen=True)
class NavState:
    """Navigation state of the CO: position NED [m], zyx Euler angles [rad], body FRD velocities."""

    p_ned: np.ndarray  #: (3,) north, east, down [m]
    euler: np.ndarray  #: (3,) roll, pitch, yaw [rad]
    nu: np.ndarray  #: (6,) u, v, w [m/s], p, q, r [rad/s]
    t: float = 0.0
    #: (3,) the current NED [m/s] where the source knows it (an EKF with a DVL water track), else None
    current_ned: np.ndarray | None = None

    @classmethod
    def from_state(cls, x_ned: np.ndarray, t: float = 0.0) -> "NavState":
        """From a 13-state [p, q (w x y z), nu] (:mod:`bulletrov.state`)."""
        x = np.asarray(x_ned, dtype=float)
        return cls(x[0:3].copy(), euler_from_quat(np.ascontiguousarray(x[3:7])), x[7:13].copy(), t)

    @property
    def yaw(self) -> float:
        return float(self.euler[2])


@dataclass(frozen=True)
class SensorInfo:
    """One sensor of the vehicle as a module may know it: its name, its type and its mount."""

    name: str  #: its name in the scenario: it publishes on ``sensors/NAME``
    type: str  #: its type (``dvl``, ``depth``, ``imu``, ...)
    position: np.ndarray  #: (3,) the mount's position, body FRD from the CO [m]
    rotation: np.ndarray  #: (3, 3) the sensor's axes in body FRD (R_body_sensor)

    @property
    def topic(self) -> str:
        """The bus topic of its measurements."""
        return f"sensors/{self.name}"


@dataclass
class ModuleContext:
    """What a module may know besides its inputs: the vehicle, the step, the initial state, the run's
    seed and the module's rate; and of the scenario: its folder, the fleet's vehicles, the vehicle's
    sensors."""

    dt: float  #: the physics step [s]
    n_thrusters: int
    vehicle: VehicleModel | None = None  #: the vehicle's model (mass matrices, thrusters); None in bare tests
    initial: NavState | None = None
    seed: int = 0  #: the scenario's seed (``simulation.seed``, or the one given to ``reset``)
    rate: float | None = None  #: this module's tick rate [Hz] (set per module by the control system)
    #: the scenario's folder: relative file names of the entry resolve against it (None: the working folder)
    base_dir: Path | None = None
    #: the names of the vehicles of a fleet, in the scenario's order (empty for a run of one vehicle)
    vehicles: tuple[str, ...] = ()
    #: the vehicle's sensors, in the scenario's order
    sensors: tuple[SensorInfo, ...] = ()

    @property
    def start(self) -> NavState:
        """The initial state (at rest at the origin when none is given)."""
        return self.initial or NavState(np.zeros(3), np.zeros(3), np.zeros(6))

    def sensor(self, topic: str) -> SensorInfo | None:
        """The sensor publishing on ``topic`` (``sensors/NAME``), None when no sensor of the vehicle does."""
        return next((s for s in self.sensors if s.topic == topic), None)


class Module:
    """Base class of every control module (built-in or plug-in).

    Class attributes: ``inputs`` and ``outputs`` map port names to their default topics; ``stage``
    orders modules within a control tick (planners 10, estimators 20, guidance 30, controllers 40);
    ``queued`` names the input ports that receive every message published since the module's previous
    tick (a list of :class:`bulletrov.control.bus.Message`, oldest first, each with ``value``, ``t``
    and ``stamp``) instead of the latest value. The scenario may rename any topic and queue more ports
    (``queued: [port, ...]``). :meth:`step` gets ``{port: value or None}`` (queued ports: a list,
    possibly empty) and returns ``{port: value}`` for the ports it publishes this tick.
    """

    type_name: ClassVar[str] = ""
    stage: ClassVar[int] = 50
    inputs: ClassVar[dict[str, str]] = {}
    outputs: ClassVar[dict[str, str]] = {}
    queued: ClassVar[frozenset[str]] = frozenset()
    #: input ports that must read another vehicle's topics (``/NAME/...``: a leader), checked when a
    #: scenario of several vehicles is loaded
    from_other_vehicle: ClassVar[frozenset[str]] = frozenset()
    #: optional pydantic model of the parameters (unknown keys and bad values then fail at load time)
    Params: ClassVar[type[BaseModel] | None] = None

    def __init_subclass__(cls, **kwargs: object) -> None:
        super().__init_subclass__(**kwargs)
        for attr in ("inputs", "outputs"):
            ports = getattr(cls, attr)
            if not isinstance(ports, dict) or not all(isinstance(k, str) and isinstance(v, str)
                                                      for k, v in ports.items()):
                raise TypeError(f"{cls.__name__}.{attr} must map port names to default topic names")
        if not isinstance(cls.queued, (set, frozenset)) or not set(cls.queued) <= set(cls.inputs):
            raise TypeError(f"{cls.__name__}.queued must be a set of its input ports ({', '.join(cls.inputs)})")
        if not set(cls.from_other_vehicle) <= set(cls.inputs):
            raise TypeError(f"{cls.__name__}.from_other_vehicle must be a set of its input ports")

    @classmethod
    def input_ports(cls, entry: dict[str, Any]) -> dict[str, str]:
        """Input ports and their default topics for a scenario entry (``inputs`` unless a module's
        ports depend on its parameters, as the EKF's one per sensor)."""
        return dict(cls.inputs)

    @staticmethod
    def entry_param(entry: dict[str, Any], key: str) -> Any:
        """A parameter of a scenario entry, given in the entry or under its ``params:`` (None if neither),
        for ports that depend on parameters, before they are validated."""
        nested = entry.get("params")
        return entry.get(key, nested.get(key) if isinstance(nested, dict) else None)

    @classmethod
    def queued_ports(cls, entry: dict[str, Any]) -> set[str]:
        """Input ports that are queued by the class (see ``queued``)."""
        return set(cls.queued)

    @classmethod
    def check_settings(cls, settings: Any, file: str, key: str, base_dir: Path | None) -> None:
        """Checks of validated parameters that need more than their model (files, shapes): raise a
        :class:`~bulletrov.errors.ConfigError` naming ``key``. Nothing by default."""

    def __init__(self, name: str, params: dict[str, Any], context: ModuleContext) -> None:
        self.name = name
        self.params = params  #: the entry's keys besides type, name, rate, inputs and outputs
        self.context = context
        #: ``params`` validated by :attr:`Params` (defaults filled in), or None without a model
        self.settings: Any = self.Params.model_validate(params) if self.Params is not None else None

    def step(self, t: float, inputs: dict[str, Any]) -> dict[str, Any]:
        raise NotImplementedError

    def speed_setpoint(self) -> float | None:
        """The speed [m/s] this module aims at now, for logs and plots (None: it has none)."""
        return None

    def activated(self, t: float, nav: NavState | None) -> None:
        """Called when the thrusters switch to one of this module's topics (``nav``: the true state then);
        a controller may take its setpoint from it. Does nothing by default."""
