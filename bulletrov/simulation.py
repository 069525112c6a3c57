"""The simulation loop: one scenario, one engine, fixed physics steps, a preallocated log."""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any
from dataclasses import dataclass, field

import numpy as np

from bulletrov.config import Scenario
from bulletrov.current import CurrentModel
from bulletrov.engines import create_engine
from bulletrov.engines.base import Engine
from bulletrov.errors import BulletrovError, ConfigError
from bulletrov.frames import euler_from_quat
from bulletrov.inputs import InputSchedule
from bulletrov.recording.topics import TopicRecorder
from bulletrov.state import make_state
from bulletrov.vehicle import VehicleModel, build_vehicle_model
from bulletrov.sensors.base import Sensor, SensorContext, Truth
from bulletrov.world.seabed import Seabed


class SimulationDiverged(BulletrovError):
    """The state became non-finite."""


@dataclass
class RunResult:
    """What a run produced: the sampled rows (engine ``out`` layout) and the timing."""

    engine: str
    columns: list[str]  #: engine out columns (north, east, down, q_w.., u.., rpm_i, thrust_i, tau_*)
    times: np.ndarray  #: (rows,) simulated time [s]
    data: np.ndarray  #: (rows, len(columns))
    steps: int  #: physics steps taken
    dt: float
    wall_time: float  #: seconds spent in the loop
    n_thrusters: int
    max_lag: float | None = None  #: with realtime pacing: largest lag behind the wall clock [s]
    error: str | None = None  #: set when the run stopped early
    error_is_config: bool = False  #: the stop was a configuration error (a module broke its contract)
    #: contact points: (t, other body name, north, east, down of the point on the other body, normal force)
    contacts: list[tuple[float, str, float, float, float, float]] = field(default_factory=list)
    extra: dict = field(default_factory=dict)

    @property
    def simulated_time(self) -> float:
        return self.steps * self.dt

    @property
    def real_time_factor(self) -> float:
        return self.simulated_time / self.wall_time if self.wall_time > 0 else math.inf

    def column(self, name: str) -> np.ndarray:
        return self.data[:, self.columns.index(name)]

    def euler(self) -> np.ndarray:
        """(rows, 3) roll, pitch, yaw [rad] (zyx, FRD in NED)."""
        q = self.data[:, 3:7]
        return np.array([euler_from_quat(np.ascontiguousarray(r)) for r in q]).reshape(-1, 3)

    def final_state(self) -> dict[str, float]:
        names = ["north", "east", "down", "roll", "pitch", "yaw", "u", "v", "w", "p", "q", "r"]
        row = self.data[-1]
        vals = list(row[0:3]) + list(euler_from_quat(np.ascontiguousarray(row[3:7]))) + list(row[7:13])
        return {n: float(v) for n, v in zip(names, vals)}


class Simulation:
    """Build the engine for a scenario and run it.

    Parameters
    ----------
    scenario
        A loaded scenario (:func:`bulletrov.config.load_scenario`).
    engine
        Engine name overriding the scenario's ``engine``.
    gui
        Open PyBullet's GUI (needs a display; Bullet engine only).
    """

    def __init__(self, scenario: Scenario, engine: str | None = None, gui: bool = False,
                 output_dir: Path | None = None) -> None:
        cfg = scenario.config
        self.scenario = scenario
        self.model: VehicleModel = build_vehicle_model(scenario.vehicle, cfg.environment)
        self.dt = float(cfg.simulation.dt)
        self.steps = int(round(cfg.simulation.duration / self.dt))
        rate = cfg.output.rate
        self.stride = 1
        if rate is not None:
            stride = 1.0 / (rate * self.dt)
            if stride < 1.0 - 1e-9 or abs(stride - round(stride)) > 1e-6:
                raise ConfigError(f"must divide the physics rate {1.0 / self.dt:g} Hz into whole steps",
                                  scenario.label, "output.rate")
            self.stride = int(round(stride))
        self.engine_name = engine or cfg.engine
        self.output_dir = output_dir
        self.inputs = InputSchedule(cfg.inputs, self.model.n_thrusters, self.dt)
        self.seabed = Seabed.from_config(scenario.world.seabed)
        self.engine: Engine = create_engine(
            self.engine_name, model=self.model, current_ned=np.array(cfg.environment.current_ned),
            dt=self.dt, integrator=cfg.simulation.integrator, gui=gui, world=scenario.world, seabed=self.seabed)
        ini = cfg.initial
        self.x0 = make_state(np.array(ini.position_ned), np.radians(ini.euler_deg), np.array(ini.velocity_body))
        self.engine.reset(self.x0)
        self.current = CurrentModel.from_config(cfg.environment, cfg.simulation.seed)
        self.current_log: list[tuple[float, float, float, float]] = []  #: t and the current NED, per update
        self._current_steps = max(1, int(round(self.current.update_period / self.dt)))
        self.sensors: list[Sensor] = self._build_sensors()
        self.control = self._build_control()
        self._recorder: TopicRecorder | None = None

    def _build_control(self):  # type: ignore[no-untyped-def]
        cfg = self.scenario.config.control
        if cfg is None:
            return None
        from bulletrov.control.module import ModuleContext, NavState
        from bulletrov.control.system import build_control

        ctx = ModuleContext(dt=self.dt, n_thrusters=self.model.n_thrusters, vehicle=self.model,
                            initial=NavState.from_state(self.x0),
                            extras={"base_dir": self.scenario.file.parent if self.scenario.file else None,
                                    "sensor_types": {f"sensors/{s.name}": s.type_name for s in self.sensors},
                                    "sensor_mounts": {f"sensors/{s.name}": (s.mount_position, s.r_body_sensor)
                                                      for s in self.sensors}})
        return build_control(cfg, self.scenario.label, ctx.extras["base_dir"], self.dt, ctx)

    def _raycast(self, origins: np.ndarray, dirs: np.ndarray, max_range: float) -> np.ndarray:
        """Ray casts for sensors: world bodies on Bullet, the seabed function elsewhere."""
        if hasattr(self.engine, "raycast_ned"):
            return self.engine.raycast_ned(origins, dirs, max_range)  # type: ignore[attr-defined]
        return np.array([self.seabed.raycast(o, d, max_range) for o, d in zip(origins, dirs)])

    def _build_sensors(self) -> list[Sensor]:
        from bulletrov.sensors.registry import SENSOR_TYPES

        cfg = self.scenario.config
        ctx = SensorContext(gravity=cfg.environment.gravity, water_density=cfg.environment.water_density,
                            seed=cfg.simulation.seed, raycast=self._raycast, engine=self.engine,
                            mounts=self.scenario.vehicle.mounts)
        sensors = []
        for i, sc in enumerate(self.scenario.sensors):
            try:
                sensor = SENSOR_TYPES[sc.type](sc, str(sc.name), ctx, self.dt)
            except ValueError as e:
                raise ConfigError(f"{e} (engine: {self.engine_name})", self.scenario.label, f"sensors.{i}.type") from None
            if self.output_dir is not None and hasattr(sensor, "output_dir"):
                sensor.output_dir = self.output_dir / "camera"  # type: ignore[attr-defined]
            sensors.append(sensor)
        return sensors

    def _sample_sensors(self, k: int, rpm: np.ndarray, wrench: np.ndarray) -> None:
        due = [s for s in self.sensors if s.due(k)]
        if due:
            truth = Truth(k * self.dt, self.engine.sample(rpm, wrench).copy(), self.engine.n_thrusters,
                          self.engine.current_ned)
            for sensor in due:
                sensor.sample(truth)

    def _live_update(self, live: Any, data: np.ndarray, k: int, force: bool = False) -> None:
        """Redraw the live view from the rows logged up to step k."""
        rows = min(k // self.stride + 1, data.shape[0])
        track = data[:rows, 0:3]
        ok = np.isfinite(track[:, 0])
        path = self.control.path if self.control is not None else None
        live.update(np.arange(rows)[ok] * self.stride * self.dt, track[ok], path, force=force)

    def _update_current(self, k: int) -> None:
        """Set the current for the next update period from the model at the vehicle's depth."""
        t = k * self.dt
        c = self.current.at(t, float(self.engine.state_ned()[2]))
        self.engine.set_current(c)
        self.current_log.append((t, float(c[0]), float(c[1]), float(c[2])))

    def _control_tick(self, k: int, rpm: np.ndarray, wrench: np.ndarray) -> np.ndarray | None:
        x = self.engine.sample(rpm, wrench)[0:13].copy()
        msgs = {f"sensors/{s.name}": s.last_delivered for s in self.sensors if s.last_delivered is not None}
        return self.control.tick(k, k * self.dt, x, msgs, self.engine.current_ned)

    def _start_recorder(self) -> None:
        """Record the bus to ``output_dir/topics.mcap`` when ``output.topics`` asks for it."""
        wanted = self.scenario.config.output.topics
        if not wanted or self.control is None or self.output_dir is None:
            return
        patterns = ["*"] if wanted is True else list(wanted)
        self._recorder = TopicRecorder(self.output_dir / "topics.mcap", patterns)
        self.control.bus.listener = self._recorder.record

    def close(self) -> None:
        if getattr(self, "_recorder", None) is not None:
            self._recorder.close()  # type: ignore[union-attr]
        for s in getattr(self, "sensors", []):
            s.close()
        self.engine.close()

    def __enter__(self) -> "Simulation":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def run(self, progress: bool = False, realtime: bool = False, live: Any = None) -> RunResult:
        """Run the whole scenario; rows every ``output.rate`` (default every physics step).

        The loop advances in chunks of constant input (at most 1000 steps; 10 ms of simulated time when
        pacing to the wall clock). A failure inside the loop stops the run; the rows so far are kept and
        ``error`` is set.
        """
        eng = self.engine
        stride = self.stride
        n = self.steps
        dt = self.dt
        rows = n // stride + 1
        data = np.full((rows, eng.out.shape[0]), np.nan)
        chunk = max(1, int(round(0.01 / dt))) if realtime else 1000
        switches = [seg[0] for seg in self.inputs.segments[1:]] + [n]
        max_lag = 0.0
        error: str | None = None
        ticks: list[float] = []  # wall clock after every chunk of 1000 steps (long-run slowdown check)
        seg_i, k = 0, 0
        control = self.control
        rpm_control: np.ndarray | None = None
        error_is_config = False
        # compile / load the kernels before the clock starts (a zero-step advance changes nothing)
        eng.advance(self.inputs.segments[0][1], self.inputs.segments[0][2], 0, data, 0, stride)
        eng.sample(self.inputs.segments[0][1], self.inputs.segments[0][2])
        bar = _progress_bar(n) if progress else None
        self._start_recorder()
        varying = self.current.varies
        upd = self._current_steps
        t0 = time.perf_counter()
        try:
            while k < n:
                while k >= switches[seg_i]:
                    seg_i += 1
                _, rpm, wrench = self.inputs.segments[seg_i]
                m = min(chunk - k % chunk, switches[seg_i] - k, n - k)
                if rpm_control is not None:
                    rpm = rpm_control
                if varying:
                    if k % upd == 0:
                        self._update_current(k)
                    m = min(m, upd - k % upd)
                if self.sensors:
                    self._sample_sensors(k, rpm, wrench)
                    m = min(m, min(s.steps_to_next(k) for s in self.sensors))
                if control is not None:
                    if control.due(k):
                        rpm_control = self._control_tick(k, rpm, wrench)
                        if rpm_control is not None:
                            rpm = rpm_control
                    m = min(m, control.steps_to_next(k))
                eng.advance(rpm, wrench, m, data, k, stride)
                k += m
                if not np.isfinite(eng.out[:13]).all():
                    raise SimulationDiverged(f"state is not finite at t <= {k * dt:.6g} s")
                if k % 1000 == 0:
                    ticks.append(time.perf_counter() - t0)
                if bar is not None:
                    bar.update(m)
                if live is not None and live.due():
                    self._live_update(live, data, k)
                if realtime:
                    lag = (time.perf_counter() - t0) - k * dt
                    if lag < 0.0:
                        time.sleep(-lag)
                    elif lag > max_lag:
                        max_lag = lag
            rpm, wrench = self.inputs.at_step(n)
            if rpm_control is not None:
                rpm = rpm_control
            if self.sensors:
                self._sample_sensors(n, rpm, wrench)
            out = eng.sample(rpm, wrench)
            if not np.isfinite(out[:13]).all():
                raise SimulationDiverged(f"state is not finite at t = {n * dt:.6g} s")
            if n % stride == 0:
                data[n // stride] = out
            kept = rows
        except BulletrovError as e:
            error = str(e)
            error_is_config = bool(getattr(e, "config", False))
            kept = (k - 1) // stride + 1 if k > 0 else 0
        except Exception as e:  # keep the log written so far; the caller reports the bug
            error = f"{type(e).__name__}: {e}"
            kept = (k - 1) // stride + 1 if k > 0 else 0
        wall = time.perf_counter() - t0
        if bar is not None:
            bar.close()
        if live is not None:
            self._live_update(live, data, k, force=True)
        if self._recorder is not None:
            self._recorder.close()  # a finished file, also after a failure
        return RunResult(
            engine=eng.name, columns=eng.out_columns, times=np.arange(kept) * stride * dt, data=data[:kept].copy(),
            steps=k, dt=dt, wall_time=wall, n_thrusters=eng.n_thrusters,
            max_lag=max_lag if realtime else None, error=error, error_is_config=error_is_config,
            contacts=self._contacts(), extra={"ticks": ticks, "current": list(self.current_log),
                                              **self._control_outputs()})

    def _control_outputs(self) -> dict:
        if self.control is None:
            return {}
        log = np.array(self.control.log, dtype=float).reshape(-1, 6)
        return {"control_log": log, "path": self.control.path, "switches": list(self.control.switch_log),
                "nav_log": np.array(self.control.nav_log, dtype=float).reshape(-1, 4)}

    def _contacts(self) -> list[tuple[float, str, float, float, float, float]]:
        raw = getattr(self.engine, "contacts", [])
        name = getattr(self.engine, "contact_body_name", str)
        return [(t, name(b), n, e, d, f) for (t, b, n, e, d, f) in raw]


def _progress_bar(total: int):  # type: ignore[no-untyped-def]
    from tqdm import tqdm

    return tqdm(total=total, unit="step", unit_scale=True, delay=2.0, mininterval=0.5, leave=False,
                desc="simulating")


def run_scenario(scenario: Scenario, engine: str | None = None, **kwargs: object) -> RunResult:
    """Build, run and close a simulation of ``scenario``."""
    with Simulation(scenario, engine=engine) as sim:
        return sim.run(**kwargs)  # type: ignore[arg-type]
