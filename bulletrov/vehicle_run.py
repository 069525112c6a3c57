"""One vehicle of a run: its model, engine (a body in the run's world), sensors, control system, inputs
and observers, stepped by :class:`~bulletrov.world_run.WorldRun` through its public methods."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Iterable, Protocol, Sequence

import numpy as np

from bulletrov.config import Scenario
from bulletrov.control.bus import Bus, BusView
from bulletrov.control.module import NavState
from bulletrov.current import CurrentModel
from bulletrov.engines import create_engine
from bulletrov.engines.base import Engine, SharedWorld
from bulletrov.errors import BulletrovError, ConfigError
from bulletrov.fields import steps_per_period
from bulletrov.inputs import InputSchedule
from bulletrov.observer import HOOKS, Observer, RunEnd, Rows, overrides, tell_end
from bulletrov.result import ResultRecorder, RunResult, empty_result
from bulletrov.sample import SampleLayout
from bulletrov.sensors.base import Sensor, SensorContext, Truth
from bulletrov.stability import STEP_MARGIN, is_stable, stable_step
from bulletrov.state import first_unphysical_row, make_state
from bulletrov.urdf_geometry import hull_box_frd
from bulletrov.config import build_vehicle_model
from bulletrov.vehicle import VehicleModel
from bulletrov.world.seabed import Seabed

if TYPE_CHECKING:
    from bulletrov.control.system import ControlSystem

BLOCK = 1000  #: most steps the engine takes in one go (observers hear of them after each block)

#: a state beyond these is not a vehicle in water any more: the run stops there
LIMITS = {"speed": 50.0, "rate": 50.0, "distance": 1e5}  # [m/s], [rad/s], [m] from the origin


class SimulationDiverged(BulletrovError):
    """The state left physical bounds (non-finite, or beyond :data:`LIMITS`)."""


def first_unphysical(x: np.ndarray) -> tuple[int, str] | None:
    """(row, cause) of the first 13-state of ``x`` (rows, 13) non-finite or beyond :data:`LIMITS`, or None."""
    i = first_unphysical_row(x, LIMITS["distance"], LIMITS["speed"], LIMITS["rate"])
    if i < 0:
        return None
    row = x[i]
    if not np.isfinite(row).all():
        return i, "the state is not finite"
    speed, rate, dist = np.abs(row[7:10]).max(), np.abs(row[10:13]).max(), np.abs(row[0:3]).max()
    if speed > LIMITS["speed"]:
        return i, f"a speed of {speed:.3g} m/s (limit {LIMITS['speed']:g} m/s)"
    if rate > LIMITS["rate"]:
        return i, f"a turn rate of {rate:.3g} rad/s (limit {LIMITS['rate']:g} rad/s)"
    return i, f"{dist:.3g} m from the origin (limit {LIMITS['distance']:g} m)"


# -- checks before the run starts: each a one-line ConfigError naming the key ----------------------
def check_step_is_stable(model: VehicleModel, cfg: Any, engine_name: str, dt: float, label: Path | str) -> None:
    """A ConfigError naming ``simulation.dt`` beyond the stable step of the vehicle (:mod:`bulletrov.stability`)."""
    integrator = cfg.simulation.integrator if engine_name == "reference" else "euler"
    current = CurrentModel.from_config(cfg.environment, 0).max_speed()
    hydro, thrusters, rho = model.hydro, model.thrusters, model.water_density
    if is_stable(hydro, thrusters, rho, dt / STEP_MARGIN, current, integrator):
        return
    limit = stable_step(hydro, thrusters, rho, current, integrator)
    raise ConfigError(f"{dt:g} s is beyond the stable step of vehicle {model.name} with the "
                      f"{integrator} integrator: at most {STEP_MARGIN * limit.dt:.3g} s ({STEP_MARGIN:.0%} of "
                      f"{limit.dt:.3g} s, where its {limit.dof} mode starts to grow)", label, "simulation.dt")


def check_start_above_seabed(model: VehicleModel, initial: Any, seabed: Seabed, label: Path | str,
                             tolerance: float = 0.01) -> None:
    """A ConfigError naming ``initial.position_ned`` when the level hull starts below the seabed (``tolerance`` [m])."""
    north, east, down = (float(v) for v in initial.position_ned)
    bottom = float(np.asarray(seabed.depth_at(north, east)))
    lowest = down + float(model.hydro.hull_bottom)
    if np.isfinite(bottom) and lowest > bottom + tolerance:
        raise ConfigError(f"the vehicle starts {lowest - bottom:.2f} m inside the seabed (the bottom is at "
                          f"{bottom:.2f} m there, the hull reaches {lowest:.2f} m)", label, "initial.position_ned")


def check_start_clear_of_bodies(engine: Engine, x0: np.ndarray, label: Path | str, tolerance: float = 0.01) -> None:
    """A ConfigError naming ``initial.position_ned`` when the hull at ``x0`` starts inside a world body."""
    engine.reset(x0)
    inside = [(name, depth) for name, depth in engine.overlaps() if name != "seabed" and depth > tolerance]
    if inside:
        name, depth = inside[0]
        others = f" (and {len(inside) - 1} more)" if len(inside) > 1 else ""
        raise ConfigError(f"the vehicle starts {depth:.2f} m inside {name}{others}", label, "initial.position_ned")


def vehicle_seed(seed: int, index: int) -> int:
    """The seed of vehicle ``index`` (0: the scenario's own; the others independent streams)."""
    if index == 0:
        return int(seed)
    return int(np.random.SeedSequence([int(seed), int(index)]).generate_state(1)[0])


class Run(Protocol):
    """What a vehicle reads of the run it belongs to (:class:`bulletrov.world_run.WorldRun` is one)."""

    dt: float
    engine_name: str
    seabed: Seabed
    world: SharedWorld
    k: int
    steps: int
    started: bool
    vehicle_names: tuple[str, ...]

    @property
    def done(self) -> bool: ...
    @property
    def end(self) -> RunEnd | None: ...
    @property
    def wall_time(self) -> float: ...
    def close_run(self) -> None: ...


class VehicleRun:
    """One vehicle of a :class:`~bulletrov.world_run.WorldRun`: its state, inputs, bus, sensors, control and
    observers (they hear :data:`bulletrov.observer.HOOKS` with this vehicle as their view).

    Parameters
    ----------
    run
        The run it belongs to (it owns the world, the bus, the clock and the seed).
    name, index, scenario
        The vehicle's name (its namespace and folder among several), place in the list and scenario.
    shared_scene, namespaced
        With several vehicles: the engine on the run's world, the topics under its name on the run's bus.
    """

    hooks = HOOKS

    def __init__(self, run: Run, name: str, index: int, scenario: Scenario, gui: bool = False,
                 output_dir: Path | None = None, observers: Iterable[Observer] = (), keep: bool = True,
                 shared_scene: bool = False, namespaced: bool = False) -> None:
        cfg = scenario.config
        self.world_run = run
        self.name = name  #: the vehicle's name: its namespace on the bus and its output folder
        self.index = index
        self.scenario = scenario
        self.namespaced = namespaced
        self.model: VehicleModel = build_vehicle_model(scenario.vehicle, cfg.environment)
        self.layout = SampleLayout(self.model.n_thrusters, self.model.command_name)
        self.dt = run.dt
        self.stride = 1  #: physics steps per output row (``output.rate``)
        if cfg.output.rate is not None:
            self.stride = steps_per_period(cfg.output.rate, self.dt, scenario.label, "output.rate")
        self.engine_name = run.engine_name
        self.output_dir = output_dir
        check_step_is_stable(self.model, cfg, self.engine_name, self.dt, scenario.label)
        self.seabed: Seabed = run.seabed
        self.engine: Engine = self._create_engine(gui, run.world if shared_scene else None)
        run.world.add(self.engine, name)
        ini = cfg.initial
        self.x0 = make_state(np.array(ini.position_ned), np.radians(ini.euler_deg), np.array(ini.velocity_body))
        try:
            check_start_above_seabed(self.model, cfg.initial, self.seabed, scenario.label)
            check_start_clear_of_bodies(self.engine, self.x0, scenario.label)
        except ConfigError:
            self.engine.close()
            raise
        self.observers: list[Observer] = []
        self._hooks: dict[str, list[Any]] = {h: [] for h in self.hooks}
        self.observer_errors: list[str] = []  #: observers that failed to finish (their files may be short)
        self._recorder = ResultRecorder() if keep else None
        for obs in ([self._recorder] if self._recorder is not None else []) + list(observers):
            self.attach(obs)
        self.rows = np.zeros((BLOCK, self.layout.size))  #: the samples of the block in progress
        self.sensors: list[Sensor] = []
        self.control: ControlSystem | None = None
        self._ended: RunEnd | None = None

    # -- building -----------------------------------------------------------------------------------
    def _create_engine(self, gui: bool, scene: SharedWorld | None) -> Engine:
        scenario, cfg = self.scenario, self.scenario.config
        extra = {"scene": scene} if scene is not None else {}
        return create_engine(
            self.engine_name, model=self.model, current_ned=np.array(cfg.environment.current_ned),
            dt=self.dt, integrator=cfg.simulation.integrator, gui=gui, world=scenario.world, seabed=self.seabed,
            actuators=[cls(params, self.model, scenario.vehicle.mounts) for cls, params in scenario.actuators],
            **extra)

    def build_episode(self, world_seed: int, bus: Bus) -> None:
        """Sensors, control system, current and inputs at their initial state, seeded from ``world_seed``."""
        cfg = self.scenario.config
        self.seed = vehicle_seed(world_seed, self.index)  #: the seed of this vehicle's random streams
        self.bus: Bus | BusView = BusView(bus, self.name) if self.namespaced else bus
        self.inputs = InputSchedule(cfg.inputs, self.model.n_thrusters, self.dt)
        self.engine.reset(self.x0)
        self.engine.set_current(np.array(cfg.environment.current_ned, dtype=float))
        self.current = CurrentModel.from_config(cfg.environment, world_seed)
        for old in self.sensors:  # the previous episode's: a camera's renderer and writers go
            old.close()
        self._current_steps = max(1, int(round(self.current.update_period / self.dt)))
        self.sensors = self._build_sensors(self.seed)
        self.control = self._build_control(self.seed)
        if self.control is not None and self.namespaced:
            self.control.publishes_truth = False  # the run publishes every vehicle's truth before any tick
        self._rpm_control: np.ndarray | None = None
        self._ended = None

    def _build_control(self, seed: int) -> "ControlSystem | None":
        cfg, plan = self.scenario.config.control, self.scenario.plan
        if cfg is None:
            return None
        if plan is None:
            raise ValueError("the scenario's control section was not checked: load scenarios with bulletrov.config")
        from bulletrov.control.module import ModuleContext, SensorInfo
        from bulletrov.control.system import build_control

        ctx = ModuleContext(dt=self.dt, n_thrusters=self.model.n_thrusters, vehicle=self.model,
                            initial=NavState.from_state(self.x0), seed=seed, base_dir=self.scenario.base_dir,
                            vehicles=self.vehicle_names,
                            sensors=tuple(SensorInfo(s.name, s.type_name, s.mount_position, s.r_body_sensor)
                                          for s in self.sensors))
        return build_control(cfg, plan, self.scenario.label, ctx, self.bus)

    def _raycast(self, origins: np.ndarray, dirs: np.ndarray, max_range: float) -> np.ndarray:
        """Ray casts for sensors (NED): world bodies on Bullet, the seabed function elsewhere."""
        if self.engine.casts_rays:
            return self.engine.raycast_ned(origins, dirs, max_range)
        return np.array([self.seabed.raycast(o, d, max_range) for o, d in zip(origins, dirs)])

    def _build_sensors(self, seed: int) -> list[Sensor]:
        from bulletrov.registry import SENSORS

        cfg = self.scenario.config
        ctx = SensorContext(gravity=cfg.environment.gravity, water_density=cfg.environment.water_density,
                            seed=seed, raycast=self._raycast, render=self.engine.render_world(),
                            mounts=self.scenario.vehicle.mounts, hull_frd=hull_box_frd(self.model.urdf),
                            state_enu=self.engine.state_enu if self.engine.native_enu else None)
        sensors = []
        for i, sc in enumerate(self.scenario.sensors):
            try:
                sensor = SENSORS[sc.type](sc, str(sc.name), ctx, self.dt)
            except ValueError as e:
                raise ConfigError(f"{e} (engine: {self.engine_name})", self.scenario.label, f"sensors.{i}.type") from None
            sensor.keep_frames = self.output_dir is None  # else the run folder's observer writes them
            sensors.append(sensor)
        return sensors

    # -- observers ----------------------------------------------------------------------------------
    def attach(self, observer: Observer) -> Observer:
        """Add an observer of this vehicle (before the first step of a run: it hears the whole run)."""
        if self.world_run.started and self.world_run.end is None:
            raise RuntimeError("attach observers before the first step (or after reset())")
        self.observers.append(observer)
        self._hooks = {h: [getattr(o, h) for o in self.observers if overrides(o, h)] for h in self.hooks}
        return observer

    def notify(self, hook: str, *args: Any) -> None:
        for fn in self._hooks[hook]:
            fn(self, *args)

    # -- what drivers and observers read --------------------------------------------------------------
    @property
    def k(self) -> int:
        """Physics steps taken."""
        return self.world_run.k

    @property
    def t(self) -> float:
        """Simulated time [s]."""
        return self.world_run.k * self.dt

    @property
    def steps(self) -> int:
        """Steps of the scenario's duration."""
        return self.world_run.steps

    @property
    def done(self) -> bool:
        """The scenario's duration is reached (or the run ended)."""
        return self.world_run.done

    @property
    def vehicle_names(self) -> tuple[str, ...]:
        """The names of every vehicle in the world when this is one of several (else empty)."""
        return self.world_run.vehicle_names if self.namespaced else ()

    @property
    def state(self) -> NavState:
        """The true state of the CO: p_ned [m], euler [rad], nu (body FRD) at :attr:`t`."""
        return NavState.from_state(self.engine.state_ned(), self.t)

    # -- the step API of one vehicle ------------------------------------------------------------------
    def set_rpm(self, rpm: Sequence[float]) -> None:
        """Open-loop RPM per thruster from the next step on, as ``inputs.rpm`` (the control system's first)."""
        rpm = np.asarray(rpm, dtype=float)
        if rpm.shape != (self.model.n_thrusters,) or not np.all(np.isfinite(rpm)):
            raise ValueError(f"set_rpm: expected {self.model.n_thrusters} finite values, got {rpm.shape}")
        self.inputs.set(self.k, rpm=rpm)

    def set_wrench(self, wrench_body: Sequence[float]) -> None:
        """External body wrench [N, N m], FRD at the CO, from the next step on (as ``inputs.wrench_body``)."""
        w = np.asarray(wrench_body, dtype=float)
        if w.shape != (6,) or not np.all(np.isfinite(w)):
            raise ValueError(f"set_wrench: expected 6 finite values, got {w.shape}")
        self.inputs.set(self.k, wrench=w)

    def publish(self, topic: str, value: Any) -> None:
        """Put a message on this vehicle's bus now, as a module would (publisher ``api``)."""
        self.bus.publish(topic, value, self.t, "api")

    def result(self) -> RunResult:
        """This vehicle's run in memory (rows only with ``keep=True``); ends the run if it has not ended."""
        if self.world_run.end is None:
            self.world_run.close_run()
        end = self._ended
        if end is None:  # the run has not taken a step: nothing to end, no rows
            return empty_result(self, RunEnd("ok", self.k, self.t, self.world_run.wall_time))
        if self._recorder is not None and self._recorder.result is not None:
            return self._recorder.result
        return empty_result(self, end)

    # -- what the run calls, step by step -------------------------------------------------------------
    def warm_ups(self) -> list[Callable[[], Any]]:
        """Calls that compile (or load) the engine's kernels before the clock (:func:`bulletrov._jit.compile_ahead`)."""
        rpm, wrench = self.inputs.at_step(self.k)
        return [lambda: (self.engine.advance(rpm, wrench, 0, self.rows), self.engine.sample(rpm, wrench))]

    def start(self) -> None:
        """The first step is about to be taken: the observers start."""
        rpm, wrench = self.inputs.at_step(self.k)
        self.engine.sample(rpm, wrench)
        self.notify("on_start")

    def inputs_at(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """(RPM, body wrench) at step ``k``: the control system's thruster command while it has one."""
        rpm, wrench = self.inputs.at_step(k)
        return (self._rpm_control if self._rpm_control is not None else rpm), wrench

    def publish_truth(self, k: int) -> None:
        t = k * self.dt
        self.bus.publish("nav/truth", NavState.from_state(self.engine.state_ned(), t), t, "simulation")

    def ticks_at(self, k: int) -> bool:
        return self.control is not None and self.control.due(k)

    def _sample_sensors(self, k: int, rpm: np.ndarray, wrench: np.ndarray) -> None:
        due = [s for s in self.sensors if s.due(k)]
        if not due:
            return
        t = k * self.dt
        truth = Truth(t, self.engine.sample(rpm, wrench).copy(), self.model.n_thrusters, self.engine.current_ned)
        for sensor in due:
            row = sensor.sample(truth)
            frame = sensor.take_frame()
            if frame is not None and self._hooks["on_frame"]:
                self.notify("on_frame", sensor, frame)
            if row is not None:
                msg = sensor.last_delivered
                assert msg is not None
                self.bus.publish(f"sensors/{sensor.name}", msg, t, sensor.name, stamp=msg[0])
                self.notify("on_sensor", sensor, row)
            elif not sensor.has_rows:
                image = sensor.take_message()  # a sonar's image
                if image is not None:
                    self.bus.publish(f"sensors/{sensor.name}", image, t, sensor.name, stamp=image[0])

    def _update_current(self, k: int) -> None:
        """The current of the next update period, at the vehicle's depth."""
        t = k * self.dt
        c = self.current.at(t, float(self.engine.state_ned()[2]))
        self.engine.set_current(c)
        self.notify("on_current", t, c)

    def before_block(self, k: int, m: int) -> tuple[np.ndarray, np.ndarray, int]:
        """The events of step ``k`` and the inputs they leave; ``m`` cut to the steps until the next event."""
        rpm, wrench = self.inputs_at(k)
        m = min(m, self.inputs.steps_to_change(k))
        if self.current.varies:
            upd = self._current_steps
            if k % upd == 0:
                self._update_current(k)
            m = min(m, upd - k % upd)
        if self.sensors:
            self._sample_sensors(k, rpm, wrench)
            m = min(m, min(s.steps_to_next(k) for s in self.sensors))
        control = self.control
        if control is not None:
            if control.due(k):
                eng = self.engine
                x = eng.sample(rpm, wrench)[self.layout.x].copy()
                rpm_control = control.tick(k, k * self.dt, x, eng.current_ned)
                if rpm_control is not None:
                    self._rpm_control = rpm_control
                    rpm = rpm_control
                self.notify("on_tick", k * self.dt)
            m = min(m, control.steps_to_next(k))
        return rpm, wrench, m

    def after_block(self, k: int, m: int) -> None:
        """The ``m`` steps from ``k`` are taken (in :attr:`rows`): observers hear them and their contacts."""
        rows_hooks = self._hooks["on_rows"]
        if rows_hooks and m:
            block_rows = Rows(k, self.dt, self.rows[:m])
            for fn in rows_hooks:
                fn(self, block_rows)
        eng = self.engine
        contacts = eng.contacts
        if contacts:
            contact_hooks = self._hooks["on_contacts"]
            if contact_hooks:
                name = eng.contact_body_name
                named = [(t, name(b), n, e, d, f) for (t, b, n, e, d, f) in contacts]
                for fn in contact_hooks:
                    fn(self, named)
            contacts.clear()

    def finish_row(self, k: int) -> None:
        """The last row: sensors at step ``k`` and the sample at ``k`` (no step taken)."""
        rpm, wrench = self.inputs_at(k)
        if self.sensors:
            self._sample_sensors(k, rpm, wrench)
        out = self.engine.sample(rpm, wrench)
        problem = first_unphysical(self.engine.views.x.reshape(1, -1))
        if problem is not None:
            raise SimulationDiverged(f"diverged at t = {k * self.dt:.6g} s: {problem[1]}")
        self.rows[0] = out
        self.notify("on_rows", Rows(k, self.dt, self.rows[:1]))

    def end(self, end: RunEnd) -> None:
        """The run ended: the control system closes, every observer hears ``end`` (see :func:`tell_end`)."""
        if self._ended is not None:
            return
        if self.control is not None:
            self.control.close()
        self._ended = end
        tell_end(self._hooks["on_end"], self, end, self.observer_errors)

    def close(self) -> None:
        """Release the vehicle's sensors and engine (its world is the run's to close)."""
        for s in self.sensors:
            s.close()
        self.engine.close()
