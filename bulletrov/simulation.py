"""The simulation loop and its step API: one scenario, one engine, fixed physics steps, observers.

``Simulation`` is driven from outside (:meth:`~Simulation.step`, :meth:`~Simulation.set_rpm`,
:meth:`~Simulation.publish`, :meth:`~Simulation.reset`); ``bulletrov run`` is one driver of it
(:meth:`~Simulation.run`), a ROS node, a Gymnasium environment or a test harness are others. What the
run produces goes to observers (:mod:`bulletrov.observer`) while it goes; the loop knows them by
that interface only.

Within a physics step k, in this order: the current is updated (when it varies), due sensors measure
and publish, due control modules tick (on ``nav/truth``, the sensor topics and whatever else is on the
bus), then the engine advances. The engine advances in blocks of constant input up to the next such
event (at most 1000 steps), and each block's samples go to the observers.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterable, Mapping, Sequence

import numpy as np

from bulletrov._jit import mark_cache_warm
from bulletrov.config import Scenario, load_scenario
from bulletrov.control.bus import Bus
from bulletrov.control.module import NavState
from bulletrov.current import CurrentModel
from bulletrov.engines import create_engine
from bulletrov.engines.base import Engine
from bulletrov.errors import BulletrovError, ConfigError
from bulletrov.fields import steps_per_period
from bulletrov.inputs import InputSchedule
from bulletrov.loop import NoSignals, RunEnded, SteppedRun
from bulletrov.observer import Observer, RunEnd, Rows
from bulletrov.result import ResultRecorder, RunResult, empty_result
from bulletrov.sample import SampleLayout
from bulletrov.sensors.base import Sensor, SensorContext, Truth
from bulletrov.stability import STEP_MARGIN, is_stable, stable_step
from bulletrov.state import first_unphysical_row, make_state
from bulletrov.urdf_geometry import hull_box_frd
from bulletrov.vehicle import VehicleModel, build_vehicle_model
from bulletrov.world.seabed import Seabed

if TYPE_CHECKING:
    from bulletrov.control.system import ControlSystem

__all__ = ["BLOCK", "LIMITS", "RunEnded", "RunResult", "Simulation", "SimulationDiverged", "first_unphysical",
           "run_scenario"]

BLOCK = 1000  #: most steps the engine takes in one go (observers hear of them after each block)


class SimulationDiverged(BulletrovError):
    """The state left physical bounds (non-finite, or beyond :data:`LIMITS`)."""


#: a state beyond these is not a vehicle in water any more: the run stops there
LIMITS = {"speed": 50.0, "rate": 50.0, "distance": 1e5}  # [m/s], [rad/s], [m] from the origin


def first_unphysical(x: np.ndarray) -> tuple[int, str] | None:
    """(row, cause) of the first of the 13-states ``x`` (rows, 13) that is non-finite or beyond
    :data:`LIMITS`; None when all are physical (a compiled scan: well under a microsecond a block)."""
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


class Simulation(SteppedRun):
    """A scenario on one engine, stepped from outside or run to its end (several vehicles in one
    world: :class:`bulletrov.fleet.Fleet`).

    Parameters
    ----------
    scenario
        A loaded scenario (:func:`bulletrov.config.load_scenario`), or see :meth:`from_file`.
    engine
        Engine name overriding the scenario's ``engine``.
    gui
        Open PyBullet's GUI (needs a display; Bullet engine only).
    output_dir
        The run's folder: cameras hand their frames to the observers instead of keeping them in memory.
        The files are written by observers (:meth:`from_file` with ``out`` attaches the standard ones,
        camera and sonar images included).
    observers
        Observers to attach (:meth:`attach` adds more before the first step).
    keep
        Keep the run in memory for :meth:`run`'s :class:`~bulletrov.result.RunResult` (rows at the
        scenario's output rate). Long runs from the command line stream to files instead.
    """

    #: the names of every vehicle in the world when this is one of several (:mod:`bulletrov.fleet`)
    vehicle_names: tuple[str, ...] = ()

    def __init__(self, scenario: Scenario, engine: str | None = None, gui: bool = False,
                 output_dir: Path | None = None, observers: Iterable[Observer] = (), keep: bool = True) -> None:
        cfg = scenario.config
        self.scenario = scenario
        self.model: VehicleModel = build_vehicle_model(scenario.vehicle, cfg.environment)
        self.layout = SampleLayout(self.model.n_thrusters, self.model.command_name)
        self.dt = float(cfg.simulation.dt)
        self.steps = int(round(cfg.simulation.duration / self.dt))  #: steps of the scenario's duration
        self.stride = 1  #: physics steps per output row (``output.rate``)
        if cfg.output.rate is not None:
            self.stride = steps_per_period(cfg.output.rate, self.dt, scenario.label, "output.rate")
        self.engine_name = engine or cfg.engine
        self.output_dir = output_dir
        self._check_step_is_stable()
        self.seabed = Seabed.from_config(scenario.world.seabed)
        self.engine: Engine = self._create_engine(gui)
        ini = cfg.initial
        self.x0 = make_state(np.array(ini.position_ned), np.radians(ini.euler_deg), np.array(ini.velocity_body))
        try:
            self._check_start_above_seabed()
            self._check_start_clear_of_bodies()
        except ConfigError:
            self.engine.close()
            raise
        self.observers: list[Observer] = []
        self._started, self._ended = False, None  # (set for each run by _build_episode)
        self._hooks: dict[str, list[Any]] = {h: [] for h in self.hooks}
        self.observer_errors: list[str] = []  #: observers that failed to finish (their files may be short)
        self._recorder = ResultRecorder() if keep else None
        for obs in ([self._recorder] if self._recorder is not None else []) + list(observers):
            self.attach(obs)
        self._rows = np.zeros((BLOCK, self.layout.size))
        self._signals: Any = NoSignals()
        self._held_signal = False  #: the last Ctrl-C / SIGTERM was held to the end of a block
        self._build_episode(int(cfg.simulation.seed))

    def _create_engine(self, gui: bool, **kwargs: Any) -> Engine:
        """The engine of this vehicle (``kwargs``: e.g. the scene it shares with others)."""
        scenario, cfg = self.scenario, self.scenario.config
        return create_engine(
            self.engine_name, model=self.model, current_ned=np.array(cfg.environment.current_ned),
            dt=self.dt, integrator=cfg.simulation.integrator, gui=gui, world=scenario.world, seabed=self.seabed,
            actuators=[cls(params, self.model, scenario.vehicle.mounts) for cls, params in scenario.actuators],
            **kwargs)

    def _check_step_is_stable(self) -> None:
        """A ConfigError naming ``simulation.dt`` when it exceeds the stable step of the vehicle and the
        integrator (:mod:`bulletrov.stability`, with :data:`STEP_MARGIN` for what the linear model leaves out)."""
        cfg = self.scenario.config
        integrator = cfg.simulation.integrator if self.engine_name == "reference" else "euler"
        current = CurrentModel.from_config(cfg.environment, 0).max_speed()
        hydro, thrusters, rho = self.model.hydro, self.model.thrusters, self.model.water_density
        if is_stable(hydro, thrusters, rho, self.dt / STEP_MARGIN, current, integrator):
            return
        limit = stable_step(hydro, thrusters, rho, current, integrator)
        raise ConfigError(f"{self.dt:g} s is beyond the stable step of vehicle {self.model.name} with the "
                          f"{integrator} integrator: at most {STEP_MARGIN * limit.dt:.3g} s ({STEP_MARGIN:.0%} of "
                          f"{limit.dt:.3g} s, where its {limit.dof} mode starts to grow)", self.scenario.label,
                          "simulation.dt")

    def _check_start_above_seabed(self, tolerance: float = 0.01) -> None:
        """A ConfigError naming ``initial.position_ned`` when the hull starts inside the seabed (its
        lowest point, level, deeper than the bottom below the CO by more than ``tolerance`` [m])."""
        north, east, down = (float(v) for v in self.scenario.config.initial.position_ned)
        bottom = float(np.asarray(self.seabed.depth_at(north, east)))
        lowest = down + float(self.model.hydro.hull_bottom)
        if np.isfinite(bottom) and lowest > bottom + tolerance:
            raise ConfigError(f"the vehicle starts {lowest - bottom:.2f} m inside the seabed (the bottom is at "
                              f"{bottom:.2f} m there, the hull reaches {lowest:.2f} m)", self.scenario.label,
                              "initial.position_ned")

    def _check_start_clear_of_bodies(self, tolerance: float = 0.01) -> None:
        """A ConfigError naming ``initial.position_ned`` when the hull starts inside a world body (an
        obstacle, a rock, the pipeline) by more than ``tolerance`` [m]; engines without collision
        geometry see none. The seabed has its own check above."""
        self.engine.reset(self.x0)
        inside = [(name, depth) for name, depth in self.engine.overlaps() if name != "seabed" and depth > tolerance]
        if inside:
            name, depth = inside[0]
            others = f" (and {len(inside) - 1} more)" if len(inside) > 1 else ""
            raise ConfigError(f"the vehicle starts {depth:.2f} m inside {name}{others}", self.scenario.label,
                              "initial.position_ned")

    @classmethod
    def from_file(cls, path: str | Path, overrides: Mapping[str, Any] | Sequence[str] | None = None,
                  out: str | Path | None = None, engine: str | None = None, plots: bool = True,
                  **kwargs: Any) -> "Simulation":
        """Load a scenario file (or a shipped scenario's name) with overrides, as ``bulletrov run``.

        ``overrides`` takes the dotted keys of ``--set`` (``{"simulation.duration": 60}`` or
        ``["simulation.duration=60"]``), checked the same way. With ``out`` the run writes the folder
        ``bulletrov run --out`` writes (streamed while it goes); ``out=None`` writes nothing.
        """
        sets = _override_list(overrides)
        scenario = load_scenario(path, sets)
        observers = list(kwargs.pop("observers", ()))
        if out is not None:
            from bulletrov.recording.outputs import RunFolder

            observers.append(RunFolder(Path(out), scenario, plots=plots and scenario.config.output.plots))
        return cls(scenario, engine=engine, output_dir=Path(out) if out is not None else None, observers=observers,
                   **kwargs)

    # -- episode state ------------------------------------------------------------------------------
    def _build_episode(self, seed: int) -> None:
        """Sensors, control system, current and inputs at their initial state for ``seed``."""
        cfg = self.scenario.config
        self.seed = seed
        self.k = 0  #: physics steps taken
        self.bus = self._new_bus()
        self.inputs = InputSchedule(cfg.inputs, self.model.n_thrusters, self.dt)
        self.engine.reset(self.x0)
        self.engine.set_current(np.array(cfg.environment.current_ned, dtype=float))
        self.current = CurrentModel.from_config(cfg.environment, self._water_seed(seed))
        for old in getattr(self, "sensors", ()):  # the previous episode's: a camera's renderer and writers go
            old.close()
        self._current_steps = max(1, int(round(self.current.update_period / self.dt)))
        self.sensors: list[Sensor] = self._build_sensors(seed)
        self.control: ControlSystem | None = self._build_control(seed)
        self._rpm_control: np.ndarray | None = None
        self._started = False
        self._ended: RunEnd | None = None
        self._wall = 0.0
        self._max_lag = 0.0
        self._compile_time = 0.0  #: of the wall time, numba's (see RunEnd.compile_time)
        self._paced = False  #: some steps were paced to the wall clock

    def _new_bus(self) -> Bus:
        """The bus of a new episode."""
        return Bus()

    def _water_seed(self, seed: int) -> int:
        """The seed of the current's random variation (the water's, shared by every vehicle in it)."""
        return seed

    def _build_control(self, seed: int) -> "ControlSystem | None":
        cfg = self.scenario.config.control
        if cfg is None:
            return None
        from bulletrov.control.module import ModuleContext
        from bulletrov.control.system import build_control

        base_dir = self.scenario.file.parent if self.scenario.file else None
        ctx = ModuleContext(dt=self.dt, n_thrusters=self.model.n_thrusters, vehicle=self.model,
                            initial=NavState.from_state(self.x0), seed=seed,
                            extras={"base_dir": base_dir, "vehicles": self.vehicle_names,
                                    "sensor_types": {f"sensors/{s.name}": s.type_name for s in self.sensors},
                                    "sensor_mounts": {f"sensors/{s.name}": (s.mount_position, s.r_body_sensor)
                                                      for s in self.sensors}})
        return build_control(cfg, self.scenario.label, base_dir, self.dt, ctx, self.bus)

    def _raycast(self, origins: np.ndarray, dirs: np.ndarray, max_range: float) -> np.ndarray:
        """Ray casts for sensors: world bodies on Bullet, the seabed function elsewhere."""
        if self.engine.casts_rays:
            return self.engine.raycast_ned(origins, dirs, max_range)
        return np.array([self.seabed.raycast(o, d, max_range) for o, d in zip(origins, dirs)])

    def _build_sensors(self, seed: int) -> list[Sensor]:
        from bulletrov.sensors.registry import SENSOR_TYPES

        cfg = self.scenario.config
        ctx = SensorContext(gravity=cfg.environment.gravity, water_density=cfg.environment.water_density,
                            seed=seed, raycast=self._raycast, engine=self.engine,
                            mounts=self.scenario.vehicle.mounts, hull_frd=hull_box_frd(self.model.urdf))
        sensors = []
        for i, sc in enumerate(self.scenario.sensors):
            try:
                sensor = SENSOR_TYPES[sc.type](sc, str(sc.name), ctx, self.dt)
            except ValueError as e:
                raise ConfigError(f"{e} (engine: {self.engine_name})", self.scenario.label, f"sensors.{i}.type") from None
            sensor.keep_frames = self.output_dir is None  # else the run folder's observer writes them
            sensors.append(sensor)
        return sensors

    # -- the step API -------------------------------------------------------------------------------
    @property
    def state(self) -> NavState:
        """The true state of the CO: p_ned [m], euler [rad], nu (body FRD) at :attr:`t`."""
        return NavState.from_state(self.engine.state_ned(), self.t)

    def set_rpm(self, rpm: Sequence[float]) -> None:
        """Open-loop RPM per thruster from the next step on, held until changed (as ``inputs.rpm``; a
        control system's thruster topic still takes precedence while it publishes)."""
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
        """Put a message on the bus now, as a module would (publisher ``api``)."""
        self.bus.publish(topic, value, self.t, "api")

    def reset(self, seed: int | None = None) -> NavState:
        """Back to the initial state; sensors, modules, current and inputs start anew. ``seed`` (an
        int) reseeds every random stream; None keeps the current seed. Observers of a run already started
        hear its end (status ``reset``) and start again with the next step. Returns :attr:`state`."""
        if self._started and self._ended is None:
            if self.done:  # stepped to the end: the run ends as `bulletrov run` ends it
                self.close_run()
            else:
                self._end("reset")
        self._build_episode(self.seed if seed is None else int(seed))
        return self.state

    def run(self, realtime: bool = False) -> RunResult:
        """The rest of the scenario, then the end of the run (what ``bulletrov run`` does).

        A failure inside the loop stops the run; the outputs keep what it did and the result says why
        (``error``). With ``realtime`` the loop is paced to the wall clock (in 10 ms slices of simulated
        time). Ctrl-C ends the run (status ``interrupted``, outputs finished) and is raised again.
        """
        self._run_to_end(realtime)
        return self.result()

    def result(self) -> RunResult:
        """The run in memory (rows only with ``keep=True``); ends the run if it has not ended (a run
        not started has no rows)."""
        if self._ended is None:
            self.close_run()
        end = self._ended or RunEnd("ok", self.k, self.t, self._wall)
        if self._recorder is not None and self._recorder.result is not None:
            return self._recorder.result
        return empty_result(self, end)

    def close(self) -> None:
        """Finish the outputs (the run ends at :attr:`t`) and release the engine."""
        try:
            if getattr(self, "_ended", True) is None:
                self.close_run()
        finally:
            for s in getattr(self, "sensors", []):
                s.close()
            self.engine.close()

    # -- the loop -----------------------------------------------------------------------------------
    def _start(self) -> None:
        if not self._started:
            self._started = True
            rpm, wrench = self.inputs.at_step(self.k)
            self.engine.advance(rpm, wrench, 0, self._rows)  # compile / load the kernels before the clock
            self.engine.sample(rpm, wrench)
            self._notify("on_start")

    def _inputs(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        rpm, wrench = self.inputs.at_step(k)
        return (self._rpm_control if self._rpm_control is not None else rpm), wrench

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
                self._notify("on_frame", sensor, frame)
            if row is not None:
                msg = sensor.last_delivered
                assert msg is not None
                self.bus.publish(f"sensors/{sensor.name}", msg, t, sensor.name, stamp=msg[0])
                self._notify("on_sensor", sensor, row)
            elif not sensor.has_rows:
                image = sensor.take_message()  # a sonar's image
                if image is not None:
                    self.bus.publish(f"sensors/{sensor.name}", image, t, sensor.name, stamp=image[0])

    def _update_current(self, k: int) -> None:
        """Set the current for the next update period from the model at the vehicle's depth."""
        t = k * self.dt
        c = self.current.at(t, float(self.engine.state_ned()[2]))
        self.engine.set_current(c)
        self._notify("on_current", t, c)

    def _before_block(self, k: int, m: int) -> tuple[np.ndarray, np.ndarray, int]:
        """The events of step ``k`` (current update, due sensors, a control tick) and the inputs they
        leave; ``m`` cut to the steps until the next event (the block of constant input)."""
        rpm, wrench = self._inputs(k)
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
                self._notify("on_tick", k * self.dt)
            m = min(m, control.steps_to_next(k))
        return rpm, wrench, m

    def _after_block(self, k: int, m: int, rows: np.ndarray) -> None:
        """The ``m`` steps from ``k`` are taken (samples in ``rows``): observers hear them and the
        contacts of the block."""
        rows_hooks = self._hooks["on_rows"]
        self.k = k + m
        if rows_hooks and m:
            block_rows = Rows(k, self.dt, rows[:m])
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

    def _advance(self, target: int, realtime: bool = False) -> None:
        """Step until ``k == target``."""
        eng, dt = self.engine, self.dt
        block = min(BLOCK, max(1, int(round(0.01 / dt)))) if realtime else BLOCK
        rows = self._rows
        self._paced = self._paced or realtime
        k_start = self.k
        t0 = time.perf_counter()
        wall0 = self._wall
        try:
            while self.k < target:
                k = self.k
                rpm, wrench, m = self._before_block(k, min(block - k % block, target - k))
                eng.advance(rpm, wrench, m, rows)
                problem = first_unphysical(rows[:m, 0:13])
                if problem is not None:  # keep the steps before it, then stop
                    self._after_block(k, problem[0], rows)
                    raise SimulationDiverged(f"diverged at t = {self.k * dt:.6g} s: {problem[1]}")
                self._after_block(k, m, rows)
                self._between_blocks(realtime, t0, k_start)  # Ctrl-C, SIGTERM, the wall clock
        finally:
            self._wall = wall0 + time.perf_counter() - t0

    def _finish(self) -> None:
        """The last row (:meth:`_finish_row`), then the end."""
        self._finish_row()
        mark_cache_warm()
        self._end("ok")

    def _finish_rows(self) -> None:
        self._finish_row()

    def _finish_row(self) -> None:
        """The last row: sensors at step k and the sample at k (no step taken)."""
        k = self.k
        rpm, wrench = self._inputs(k)
        if self.sensors:
            self._sample_sensors(k, rpm, wrench)
        out = self.engine.sample(rpm, wrench)
        problem = first_unphysical(self.engine.views.x.reshape(1, -1))
        if problem is not None:
            raise SimulationDiverged(f"diverged at t = {k * self.dt:.6g} s: {problem[1]}")
        self._rows[0] = out
        self._notify("on_rows", Rows(k, self.dt, self._rows[:1]))

    def _end(self, status: str, error: str | None = None, error_is_config: bool = False) -> None:
        if self._ended is not None:
            return
        if self.control is not None:
            self.control.close()
        self._ended = RunEnd(status=status, steps=self.k, t=self.t, wall_time=self._wall, error=error,
                             error_is_config=error_is_config, max_lag=self._max_lag if self._paced else None,
                             compile_time=self._compile_time)
        self._tell_end(self._ended)


def _override_list(overrides: Mapping[str, Any] | Sequence[str] | None) -> list[Any]:
    """``{"a.b": 1}`` as (key, plain Python value) pairs, ``["a.b=1"]`` as ``--set`` text."""
    if overrides is None:
        return []
    if isinstance(overrides, Mapping):
        return [(str(key), _plain(value)) for key, value in overrides.items()]
    return [str(o) for o in overrides]


def _plain(value: Any) -> Any:
    """NumPy scalars and arrays (a sweep's values) as the Python values a scenario file would give."""
    if isinstance(value, np.ndarray | np.generic):
        return value.tolist()
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def run_scenario(scenario: Scenario, engine: str | None = None, **kwargs: object) -> RunResult:
    """Build, run and close a simulation of ``scenario`` (the result kept in memory)."""
    with Simulation(scenario, engine=engine) as sim:
        return sim.run(**kwargs)  # type: ignore[arg-type]
