"""The engine interface: a fixed-step integrator of one vehicle driven by thruster RPM and a wrench."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Mapping, Sequence

import numpy as np

from bulletrov.actuators.base import Actuator
from bulletrov.actuators.thrust_forces import ThrustForces
from bulletrov.sample import SampleLayout
from bulletrov.thrusters import MODEL_KT, discrete_dynamics, motor_params
from bulletrov.vehicle import VehicleModel

if TYPE_CHECKING:
    from bulletrov.world.config import WorldConfig
    from bulletrov.world.seabed import Seabed


@dataclass(frozen=True)
class RenderWorld:
    """What an imaging sensor renders (:meth:`Engine.render_world`): the vehicle's PyBullet world."""

    client: int  #: the PyBullet physics client
    body: int  #: the sensor's own vehicle
    world: "WorldConfig | None"  #: the world description the bodies were built from
    seabed: "Seabed"
    world_bodies: Mapping[int, str]  #: every other body by id: the world's, the other vehicles'
    reflectivity: Mapping[int, float]  #: acoustic reflectivity of the world's bodies, 0..1


class SharedWorld:
    """The world several vehicles share, one engine per vehicle: :meth:`advance` steps them together.

    Engines whose vehicles cannot touch (no collision geometry) step one after another over a block,
    which is the same; an engine with collisions overrides this with a loop in lockstep (every vehicle's
    forces, one physics step of the world, every vehicle's contacts).
    """

    def __init__(self, dt: float, **_: object) -> None:
        self.dt = float(dt)
        self.engines: list[Engine] = []
        self.names: dict[int, str] = {}  #: body id -> name, of the world's bodies and the vehicles'

    def add(self, engine: "Engine", name: str) -> None:
        """``engine`` (built on this world) is the vehicle ``name`` from now on."""
        self.engines.append(engine)

    def advance(self, inputs: Sequence[tuple[np.ndarray, np.ndarray]], n: int, rows: Sequence[np.ndarray]) -> None:
        """``n`` steps of every engine (in the order added) with constant (rpm, wrench) ``inputs[i]``;
        ``rows[i][j]`` receives engine i's sample at the start of step j."""
        for engine, (rpm, wrench), out in zip(self.engines, inputs, rows):
            engine.advance(rpm, wrench, n, out)

    def close(self) -> None:
        pass


class Engine:
    """One vehicle in one world, stepped at a fixed ``dt``.

    ``step(rpm, wrench_body)`` samples the current state and advances one step: ThrustForces turns the
    RPM command into a body wrench, ``wrench_body`` (FRD at the CO) is added, the engine adds the water's
    forces itself. After a call, :attr:`out` holds the sample at the *start* of that step, laid out as
    :class:`bulletrov.sample.SampleLayout` says (:attr:`views` names its parts).

    ``sample(...)`` fills :attr:`out` without advancing; ``state_ned()`` is the current 13-state.
    """

    name = "engine"
    casts_rays = False  #: :meth:`raycast_ned` sees the world's bodies (else sensors use the seabed function)
    native_enu = False  #: the engine works in world ENU / body FLU: :meth:`state_enu` gives its native state
    World: type[SharedWorld] = SharedWorld  #: what several vehicles of this engine share (``scene=``)

    def __init__(self, model: VehicleModel, current_ned: np.ndarray, dt: float,
                 actuators: Sequence[Actuator] = ()) -> None:
        self.model = model
        #: force models besides the thrusters and the water (a tether, ...): their wrench is added to
        #: the external wrench each step, before the added-mass solve
        self.actuators: list[Actuator] = list(actuators)
        self.dt = float(dt)
        self.current_ned = np.asarray(current_ned, dtype=float)
        self.thrusters = ThrustForces(model, self.current_ned)
        n = model.n_thrusters
        self.n_thrusters = n
        self.layout = SampleLayout(n, model.command_name)
        self.out = self.layout.empty()
        self.views = self.layout.views(self.out)  #: named views of :attr:`out`
        if model.thrusters.model == MODEL_KT:
            tc = model.thruster_time_constant if len(model.thruster_time_constant) == n else np.zeros(n)
            self.motor = np.zeros(n)  #: shaft speeds [RPM] (the thrusters start at rest)
            self.motor_lag = motor_params(tc, model.thrusters.max_rpm, self.dt)  #: lag factors (1: none), max RPM
        else:  # the thruster dynamics K(s), exactly discretised at dt; N states of order k
            num, den = model.thruster_dynamics if model.thruster_dynamics is not None else (None, None)
            self.motor_lag = discrete_dynamics(num, den, self.dt)
            self.motor = np.zeros(n * int(self.motor_lag[0]))
        self.previous_velocity = np.zeros(6)  #: velocity_ned() of the previous step (accelerations)
        #: (t, other body id, contact point on the other body NED [m], normal force [N]) of the steps
        #: taken since the simulation last collected them (engines without collisions: none)
        self.contacts: list[tuple[float, int, float, float, float, float]] = []

    def set_current(self, current_ned: np.ndarray) -> None:
        """The current [m/s NED] from the next step on (written in place: the actuators share the array)."""
        self.current_ned[:] = current_ned

    def reset(self, x_ned: np.ndarray) -> None:
        raise NotImplementedError

    def render_world(self) -> RenderWorld | None:
        """The world as cameras and sonars render it; None for an engine without one (no imaging sensors)."""
        return None

    def state_enu(self) -> np.ndarray:
        """The CO state in world ENU / body FLU, for engines that work in those frames (:attr:`native_enu`)."""
        raise NotImplementedError(f"the {self.name} engine works in NED")

    def state_ned(self) -> np.ndarray:
        raise NotImplementedError

    def external_wrench(self, wrench_body: np.ndarray) -> np.ndarray:
        """``wrench_body`` plus the wrench of every extra actuator at the current state (FRD at the CO)."""
        if not self.actuators:
            return wrench_body
        x = self.state_ned()
        total = np.array(wrench_body, dtype=float)
        for a in self.actuators:
            total += a.wrench(x, self.current_ned)
        return total

    def sample(self, rpm: np.ndarray, wrench_body: np.ndarray) -> np.ndarray:
        """Fill :attr:`out` with the sample at the current state (nothing advances)."""
        return self._sample(rpm, self.external_wrench(wrench_body))

    def step(self, rpm: np.ndarray, wrench_body: np.ndarray) -> np.ndarray:
        """Sample, then advance one step; returns :attr:`out`."""
        return self._step(rpm, self.external_wrench(wrench_body))

    def advance(self, rpm: np.ndarray, wrench_body: np.ndarray, n: int, rows: np.ndarray) -> None:
        """``n`` steps with constant inputs; ``rows[i]`` receives the sample at the start of step i
        (``rows`` is at least (n, layout.size)). With extra actuators, step by step (their wrench follows
        the state); otherwise the engine's own fast loop."""
        if self.actuators:
            for i in range(n):
                rows[i] = self.step(rpm, wrench_body)
        else:
            self._advance(rpm, wrench_body, n, rows)

    # -- what an engine implements (``wrench_body`` already holds the extra actuators' part) ----------
    def _sample(self, rpm: np.ndarray, wrench_body: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def _step(self, rpm: np.ndarray, wrench_body: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def _advance(self, rpm: np.ndarray, wrench_body: np.ndarray, n: int, rows: np.ndarray) -> None:
        """The engine's loop of ``n`` steps (a faster one may override this; the result is the same)."""
        for i in range(n):
            rows[i] = self._step(rpm, wrench_body)

    def contact_body_name(self, body_id: int) -> str:
        """The world body a contact is with, by name."""
        return f"body_{body_id}"

    def overlaps(self) -> list[tuple[str, float]]:
        """World bodies the vehicle overlaps at its present pose, each with the depth [m] it is inside
        (only engines with collision geometry; the others see no bodies)."""
        return []

    def raycast_ned(self, origins_ned: np.ndarray, directions_ned: np.ndarray, max_range: float) -> np.ndarray:
        """Ranges [m] along unit NED rays to the first world body (only where :attr:`casts_rays`)."""
        raise NotImplementedError(f"the {self.name} engine casts no rays")

    def close(self) -> None:
        pass
