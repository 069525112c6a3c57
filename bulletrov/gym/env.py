"""``ScenarioEnv``: a scenario as a Gymnasium environment, on the step API of :class:`~bulletrov.Simulation`.

Each ``step(action)`` holds the action's RPM (:meth:`Simulation.set_rpm`) for one control period of
physics steps. The agent is the thrusters' only driver (:func:`agent_overrides`; the wrench of
``inputs`` stays, as a disturbance); the other modules keep running on the bus (``env.sim.bus``).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping, Sequence

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from bulletrov.config import Scenario, load_scenario
from bulletrov.control.allocation import ThrustAllocator
from bulletrov.control.module import NavState
from bulletrov.frames import quat_to_rotation
from bulletrov.gym.tasks import TASKS, Task
from bulletrov.sensors.base import Sensor
from bulletrov.sensors.camera import CameraSensor
from bulletrov.sensors.sonar import SonarSensor
from bulletrov.simulation import Simulation, SimulationDiverged, _override_list

ACTIONS = ("rpm", "wrench")
OBSERVATIONS = ("state", "sensors")


class ScenarioEnv(gymnasium.Env, EzPickle):
    """A bulletrov scenario as a Gymnasium environment.

    Parameters
    ----------
    scenario
        A scenario file or the name of a shipped scenario (``"dp_current"``).
    task
        A :class:`~bulletrov.gym.tasks.Task`, or the name of a shipped one (:data:`~bulletrov.gym.TASKS`)
        built with ``task_kwargs``.
    overrides
        Dotted scenario keys, as :meth:`Simulation.from_file` takes them (``{"simulation.duration": 60}``).
    action
        ``"rpm"``: one value per thruster in [-1, 1], times the vehicle's ``max_rpm``. ``"wrench"``: a
        body wrench X Y Z K M N (FRD at the CO) in [-1, 1], times :attr:`wrench_scale` (the most each
        axis gets from the thrusters at rest [N, N m]), turned into RPM by the controllers'
        :class:`ThrustAllocator` once per period. Values outside [-1, 1] are clipped.
    action_period
        Seconds of simulated time each action is held (a whole number of physics steps).
    observation
        ``"state"``: the task's float32 Box (the 12 true navigation states and the task's features).
        ``"sensors"``: a Dict of each sensor's newest measurement (its outputs, ``valid``, ``age`` [s]; zeros
        before the first; a camera's uint8 image).
    engine
        Engine name overriding the scenario's.

    The episode is truncated at the scenario's duration and terminated when the task says so or the
    state diverges (``info["diverged"]`` says why).
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, scenario: str | Path = "dp_current", task: str | Task = "station_keeping", *,
                 task_kwargs: Mapping[str, Any] | None = None,
                 overrides: Mapping[str, Any] | Sequence[str] | None = None, action: str = "rpm",
                 action_period: float = 0.1, observation: str = "state", engine: str | None = None,
                 render_mode: str | None = None) -> None:
        EzPickle.__init__(self, scenario, task, task_kwargs=task_kwargs, overrides=overrides, action=action,
                          action_period=action_period, observation=observation, engine=engine,
                          render_mode=render_mode)
        if action not in ACTIONS:
            raise ValueError(f"action: expected one of {', '.join(ACTIONS)}, got {action!r}")
        if observation not in OBSERVATIONS:
            raise ValueError(f"observation: expected one of {', '.join(OBSERVATIONS)}, got {observation!r}")
        if render_mode is not None:
            raise ValueError(f"render_mode: this environment renders nothing (a camera is an observation), "
                             f"got {render_mode!r}")
        if engine is not None and engine not in ("bullet", "reference"):
            raise ValueError(f"engine: expected bullet or reference, got {engine!r}")
        if not isinstance(scenario, (str, Path)):
            raise ValueError(f"scenario: expected a scenario file or a shipped scenario's name, got {scenario!r}")
        if overrides is not None and not (isinstance(overrides, Mapping) or (
                isinstance(overrides, Sequence) and not isinstance(overrides, str)
                and all(isinstance(o, str) for o in overrides))):
            raise ValueError(f"overrides: expected a mapping of dotted keys or a list of 'KEY=VALUE', got {overrides!r}")
        self.task: Task = _make_task(task, task_kwargs)
        self.action_mode, self.observation_mode = action, observation
        #: the scenario as loaded (with the controllers the environment drops)
        sets = _override_list(overrides)
        self.scenario: Scenario = load_scenario(scenario, sets)
        self.period = _period_steps(action_period, float(self.scenario.config.simulation.dt))  #: physics steps
        self.action_period = self.period * float(self.scenario.config.simulation.dt)  #: [s]
        driven = load_scenario(scenario, sets + agent_overrides(self.scenario))
        self.sim = Simulation(driven, engine=engine, keep=False)  #: what runs
        tp = self.sim.model.thrusters
        self.max_rpm = np.asarray(tp.max_rpm, dtype=float)  #: [RPM] per thruster: action 1 in rpm mode
        self.wrench_scale = np.zeros(6)  #: [N, N m] per body axis: action 1 in wrench mode
        self._allocator: ThrustAllocator | None = None
        if action == "rpm":
            self.action_space = spaces.Box(-1.0, 1.0, (self.sim.model.n_thrusters,), np.float32)
        else:
            self._allocator = ThrustAllocator(tp, self.sim.model.water_density)
            lo, hi = self._allocator.thrust_limits(np.zeros(6))
            self.wrench_scale = np.abs(tp.allocation) @ np.maximum(-lo, hi)
            self.action_space = spaces.Box(-1.0, 1.0, (6,), np.float32)
        self._cameras = [s for s in self.sim.sensors if isinstance(s, CameraSensor)]
        self._images: dict[str, np.ndarray] = {}  #: the newest frame of each camera
        try:
            self.task.setup(self)
        except ValueError:
            self.sim.close()
            raise
        if observation == "state":
            self.observation_space = self.task.observation_space()
        else:
            if not self.sim.sensors:
                self.sim.close()
                raise ValueError(f"observation: 'sensors', but scenario {self.scenario.label} has no sensors")
            self.observation_space = _sensor_space(self.sim.sensors)

    # -- gymnasium API ------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        """Back to the initial state; ``seed`` (None: drawn from the generator) reseeds every random stream."""
        super().reset(seed=seed)
        sim_seed = int(seed) if seed is not None else int(self.np_random.integers(2**31 - 1))
        self.sim.reset(seed=sim_seed)
        self._images = {}
        self._cameras = [s for s in self.sim.sensors if isinstance(s, CameraSensor)]  # built anew
        if self._allocator is not None:  # its thrusters-off memory starts empty
            self._allocator = ThrustAllocator(self.sim.model.thrusters, self.sim.model.water_density)
        self.task.reset(self)
        nav = self.sim.state
        return self._observe(nav), {"t": self.sim.t, "seed": sim_seed, **self.task.info(nav)}

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """Hold ``action`` for one control period; returns (observation, reward, terminated, truncated, info)."""
        sim = self.sim
        a = np.asarray(action, dtype=float)
        if a.shape != self.action_space.shape or not np.isfinite(a).all():
            raise ValueError(f"action: expected {self.action_space.shape[0]} finite values in [-1, 1], got "
                             f"{np.array2string(a, precision=3)}")
        a = a.clip(-1.0, 1.0)
        sim.set_rpm(self._rpm(a))
        info: dict[str, Any] = {}
        try:
            sim.step(min(self.period, sim.steps - sim.k))
        except SimulationDiverged as e:
            info["diverged"] = str(e)
        for cam in self._cameras:  # the newest frame is kept, older ones let go (memory stays flat)
            if cam.frames:
                self._images[cam.name] = cam.frames[-1][1]
                cam.frames.clear()
        nav = sim.state
        terminated = bool("diverged" in info or self.task.terminated(nav))
        truncated = bool(not terminated and sim.k >= sim.steps)
        info.update(t=sim.t, **self.task.info(nav))
        return self._observe(nav), float(self.task.reward(nav, a)), terminated, truncated, info

    def close(self) -> None:
        """Release the simulation (its PyBullet client)."""
        sim = getattr(self, "sim", None)
        if sim is not None:
            sim.close()
            self.sim = None  # type: ignore[assignment]

    # -- glue ---------------------------------------------------------------------------------------
    def _rpm(self, a: np.ndarray) -> np.ndarray:
        if self._allocator is None:
            return a * self.max_rpm
        x = self.sim.engine.state_ned()
        nu_r = np.array(x[7:13], dtype=float)
        nu_r[0:3] -= quat_to_rotation(np.ascontiguousarray(x[3:7])).T @ self.sim.engine.current_ned
        return self._allocator.rpm(a * self.wrench_scale, nu_r)

    def _observe(self, nav: NavState) -> Any:
        if self.observation_mode == "state":
            return self.task.observation(nav)
        return self.sensor_observation()

    def sensor_observation(self) -> dict[str, Any]:
        """The newest measurement of every sensor of the scenario, as ``observation="sensors"`` gives it."""
        out: dict[str, Any] = {}
        t = self.sim.t
        for s in self.sim.sensors:
            if isinstance(s, CameraSensor):
                img = self._images.get(s.name)
                shape = self.observation_space[s.name].shape
                out[s.name] = np.zeros(shape, np.uint8) if img is None else img.copy()
                continue
            last = s.last_delivered
            if isinstance(s, SonarSensor):  # the newest intensity image (range_bins, beams)
                out[s.name] = np.zeros((s.bins, s.n_beams), np.float32) if last is None else \
                    np.array(last[1]["intensity"], dtype=np.float32)
                continue
            fields: dict[str, np.ndarray] = {}
            for o in s.outputs:
                v = np.zeros(o.shape) if last is None else last[1][o.name]
                fields[o.name] = np.array(v, dtype=np.float32).reshape(o.shape)
            fields["valid"] = np.array([0.0 if last is None else float(last[2])], np.float32)
            fields["age"] = np.array([0.0 if last is None else max(0.0, t - last[0])], np.float32)
            out[s.name] = fields
        return out


def agent_overrides(scenario: Scenario) -> list[tuple[str, Any]]:
    """Overrides that make the agent the thrusters' only driver: the modules that drive them (an ``rpm``
    port, or the thruster topic or a switch's) dropped, with their switches, and the open-loop RPM."""
    cfg = scenario.config
    sets: list[tuple[str, Any]] = []
    if cfg.control is not None and scenario.plan is not None:
        driving = {cfg.control.thrusters} | {sw.thrusters for sw in cfg.control.switches}
        kept, dropped = [], set()
        for entry, spec in zip(cfg.control.modules, scenario.plan.modules):
            if "rpm" in spec.outputs or driving & set(spec.outputs.values()):
                dropped.add(spec.name)
            else:
                kept.append(entry)
        switches = [sw.model_dump(exclude_none=True) for sw in cfg.control.switches
                    if sw.thrusters is None and sw.module not in dropped]
        sets += [("control.thrusters", None), ("control.modules", kept), ("control.switches", switches)]
    schedule = [{k: v for k, v in e.model_dump(exclude_none=True).items() if k != "rpm"} for e in cfg.inputs.schedule]
    sets += [("inputs.rpm", None), ("inputs.schedule", [e for e in schedule if len(e) > 1])]
    return sets


def _period_steps(action_period: Any, dt: float) -> int:
    """Physics steps of one control period (ValueError unless a whole number)."""
    if isinstance(action_period, bool) or not isinstance(action_period, (int, float)) or \
            not math.isfinite(action_period) or action_period <= 0:
        raise ValueError(f"action_period: expected a positive number of seconds, got {action_period!r}")
    n = int(round(action_period / dt))
    if n < 1 or abs(n * dt - action_period) > 1e-9 * max(1.0, action_period):
        raise ValueError(f"action_period: {action_period:g} s is not a whole number of physics steps "
                         f"(simulation.dt = {dt:g} s)")
    return n


def _make_task(task: str | Task, kwargs: Mapping[str, Any] | None) -> Task:
    if isinstance(task, Task):
        if kwargs:
            raise ValueError("task_kwargs: only with a task given by name")
        return task
    if isinstance(task, type) and issubclass(task, Task):
        return task(**(kwargs or {}))
    if not isinstance(task, str) or task not in TASKS:
        raise ValueError(f"task: expected a Task or one of {', '.join(TASKS)}, got {task!r}")
    try:
        return TASKS[task](**(kwargs or {}))
    except TypeError as e:
        raise ValueError(f"task_kwargs: {e}") from None


def _sensor_space(sensors: list[Sensor]) -> spaces.Dict:
    entries: dict[str, spaces.Space] = {}
    for s in sensors:
        if isinstance(s, CameraSensor):
            cfg = s.cfg
            entries[s.name] = spaces.Box(0, 255, (int(cfg.height), int(cfg.width), 3), np.uint8)  # type: ignore[attr-defined]
            continue
        if isinstance(s, SonarSensor):
            entries[s.name] = spaces.Box(0.0, np.inf, (s.bins, s.n_beams), np.float32)
            continue
        fields: dict[str, spaces.Space] = {o.name: spaces.Box(-np.inf, np.inf, o.shape, np.float32) for o in s.outputs}
        fields["valid"] = spaces.Box(0.0, 1.0, (1,), np.float32)
        fields["age"] = spaces.Box(0.0, np.inf, (1,), np.float32)
        entries[s.name] = spaces.Dict(fields)
    return spaces.Dict(entries)
