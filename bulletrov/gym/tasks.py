"""Tasks: what an agent is asked to do in a scenario, as its observation, reward and termination.

A task subclasses :class:`Task` (the math lives in :mod:`bulletrov.gym.rewards`). Its state observation
starts with the 12 navigation states of the truth (``STATE``: north, east, down [m], roll, pitch, yaw
[rad], u, v, w [m/s], p, q, r [rad/s], NED/FRD at the CO), then its own ``features``, as float32.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, ClassVar, Protocol

import numpy as np
from gymnasium import spaces

from bulletrov.control.module import NavState
from bulletrov.gym import rewards

if TYPE_CHECKING:
    from bulletrov.config import Scenario
    from bulletrov.observer import VehicleView


class ScenarioEnv(Protocol):
    """What a task reads of its environment (:class:`bulletrov.gym.env.ScenarioEnv` is one)."""

    @property
    def scenario(self) -> "Scenario": ...
    @property
    def sim(self) -> "VehicleView": ...

#: names of the first 12 entries of every task's state observation
STATE = ("north", "east", "down", "roll", "pitch", "yaw", "u", "v", "w", "p", "q", "r")


def nav_from_observation(obs: np.ndarray, t: float = 0.0) -> NavState:
    """The NavState in the first 12 entries of a task's state observation."""
    o = np.asarray(obs, dtype=float)
    return NavState(o[0:3].copy(), o[3:6].copy(), o[6:12].copy(), t)


class Task:
    """Base class of a task: subclasses set ``name`` and ``features`` (appended to the 12 states, from
    :meth:`feature_values`) and override what they need; the base task's reward is 0, never terminated."""

    name: ClassVar[str] = "none"
    features: ClassVar[tuple[str, ...]] = ()

    def setup(self, env: "ScenarioEnv") -> None:
        """Once, after the simulation is built: read setpoints or the path from ``env.sim`` or
        ``env.scenario`` (as loaded, with its controllers); ValueError for a scenario it cannot run on."""
        self.env = env

    def reset(self, env: "ScenarioEnv") -> None:
        """At the start of each episode (after ``env.sim.reset``)."""

    def observation_space(self) -> spaces.Space:
        """A Box of the 12 states and the task's features (float32, unbounded)."""
        n = len(STATE) + len(self.features)
        return spaces.Box(-np.inf, np.inf, (n,), np.float32)

    def feature_values(self, nav: NavState) -> list[float]:
        """The task's features for this state (as many as ``features`` names)."""
        return []

    def observation(self, nav: NavState) -> np.ndarray:
        """The state observation: the 12 states of ``nav`` and the task's features."""
        return np.array([*nav.p_ned, *nav.euler, *nav.nu, *self.feature_values(nav)], dtype=np.float32)

    def reward(self, nav: NavState, action: np.ndarray) -> float:
        """Reward of the control period that ended in ``nav``, with the (normalised) ``action`` held."""
        return 0.0

    def terminated(self, nav: NavState) -> bool:
        """The episode is over in ``nav`` (goal reached or failed); truncation at the duration is separate."""
        return False

    def info(self, nav: NavState) -> dict[str, Any]:
        """Extra figures for the step's ``info``."""
        return {}


class StationKeeping(Task):
    """Hold a position and heading (default: the scenario's DP setpoint, else the initial pose). Reward
    :func:`rewards.station_keeping_reward`; terminated beyond ``max_distance`` [m] from the setpoint."""

    name = "station_keeping"
    features = ("error_north", "error_east", "error_down", "error_heading")

    def __init__(self, setpoint_ned: list[float] | None = None, heading_deg: float | None = None,
                 max_distance: float = 10.0, w_heading: float = 1.0, w_effort: float = 0.1) -> None:
        if max_distance <= 0:
            raise ValueError(f"task_kwargs: max_distance must be > 0, got {max_distance!r}")
        if setpoint_ned is not None and np.shape(setpoint_ned) != (3,):
            raise ValueError(f"task_kwargs: setpoint_ned must be 3 numbers (north, east, down), got {setpoint_ned!r}")
        self._given = (setpoint_ned, heading_deg)
        self.max_distance, self.w_heading, self.w_effort = float(max_distance), float(w_heading), float(w_effort)

    def setup(self, env: "ScenarioEnv") -> None:
        super().setup(env)
        position, heading = self._given
        sp = _dp_setpoint(env.scenario)
        start = NavState.from_state(env.sim.x0)
        if position is None:
            position = sp["position_ned"] if sp.get("position_ned") is not None else start.p_ned
        if heading is None:
            heading = sp["heading_deg"] if sp.get("heading_deg") is not None else math.degrees(start.yaw)
        self.setpoint = np.array(position, dtype=float)  #: [m] NED
        self.heading = math.radians(float(heading))  #: [rad]

    def error(self, nav: NavState) -> np.ndarray:
        """(north, east, down [m], heading [rad]) error of ``nav`` from the setpoint."""
        if nav is not getattr(self, "_nav", None):  # once per state: observation, reward and info share it
            self._nav, self._error = nav, rewards.pose_error(nav.p_ned, nav.yaw, self.setpoint, self.heading)
        return self._error

    def feature_values(self, nav: NavState) -> list[float]:
        return self.error(nav).tolist()

    def reward(self, nav: NavState, action: np.ndarray) -> float:
        return rewards.station_keeping_reward(self.error(nav), rewards.effort(action), self.w_heading, self.w_effort)

    def terminated(self, nav: NavState) -> bool:
        return bool(rewards.squared_distance(self.error(nav)) > self.max_distance * self.max_distance)

    def info(self, nav: NavState) -> dict[str, Any]:
        e = self.error(nav)
        return {"distance": math.sqrt(rewards.squared_distance(e)), "heading_error": float(e[3])}


class DepthHold(Task):
    """Hold a depth (``depth`` [m]; default: the initial one); :func:`rewards.depth_reward`, ``max_error`` [m]."""

    name = "depth_hold"
    features = ("error_depth",)

    def __init__(self, depth: float | None = None, max_error: float = 5.0, w_heave: float = 0.5,
                 w_effort: float = 0.1) -> None:
        if max_error <= 0:
            raise ValueError(f"task_kwargs: max_error must be > 0, got {max_error!r}")
        self._given = depth
        self.max_error, self.w_heave, self.w_effort = float(max_error), float(w_heave), float(w_effort)

    def setup(self, env: "ScenarioEnv") -> None:
        super().setup(env)
        self.depth = float(self._given) if self._given is not None else float(env.sim.x0[2])  #: [m]

    def feature_values(self, nav: NavState) -> list[float]:
        return [float(nav.p_ned[2]) - self.depth]

    def reward(self, nav: NavState, action: np.ndarray) -> float:
        heave = float(nav.nu[2])  # body w; level the vehicle, close to the rate of depth
        return rewards.depth_reward(float(nav.p_ned[2]) - self.depth, heave, rewards.effort(action), self.w_heave,
                                    self.w_effort)

    def terminated(self, nav: NavState) -> bool:
        return abs(float(nav.p_ned[2]) - self.depth) > self.max_error

    def info(self, nav: NavState) -> dict[str, Any]:
        return {"depth_error": float(nav.p_ned[2]) - self.depth}


class PathFollowing(Task):
    """Follow the path of the scenario's planner module. Reward :func:`rewards.path_reward`; terminated
    within ``end_tolerance`` [m] of its end or beyond ``max_cross_track`` [m] from it."""

    name = "path_following"
    features = ("cross_track", "error_heading", "error_depth", "remaining")

    def __init__(self, max_cross_track: float = 10.0, end_tolerance: float = 1.0, w_cross: float = 0.5,
                 w_depth: float = 0.5, w_effort: float = 0.1) -> None:
        if max_cross_track <= 0 or end_tolerance < 0:
            raise ValueError("task_kwargs: max_cross_track must be > 0 and end_tolerance >= 0")
        self.max_cross_track, self.end_tolerance = float(max_cross_track), float(end_tolerance)
        self.w_cross, self.w_depth, self.w_effort = float(w_cross), float(w_depth), float(w_effort)

    def setup(self, env: "ScenarioEnv") -> None:
        super().setup(env)
        self._read_path(env)

    def _read_path(self, env: "ScenarioEnv") -> None:
        from bulletrov.control.planners import PathPlanner

        sim = env.sim
        planners = [s.module for s in (sim.control.slots if sim.control is not None else [])
                    if isinstance(s.module, PathPlanner)]
        if not planners:
            raise ValueError(f"task path_following: scenario {sim.scenario.label} has no planner module "
                             "(control.modules: - {type: planner, path: ...})")
        self.path = np.array(planners[0].waypoints, dtype=float)  #: (n, 3) NED [m]
        self.cumulative = rewards.path_lengths(self.path)
        self.length = float(self.cumulative[-1])  #: [m]
        self._segment = 0
        self._nav: NavState | None = None
        self._point = rewards.locate_on_path(self.path, self.cumulative, np.asarray(sim.x0[0:3]), 0)
        self._along = self._point.along

    def reset(self, env: "ScenarioEnv") -> None:
        self._read_path(env)

    def _locate(self, nav: NavState) -> rewards.PathPoint:
        """Where ``nav`` is on the path (once per state; the search moves forward from the last segment)."""
        if nav is not self._nav:
            self._nav = nav
            self._point = rewards.locate_on_path(self.path, self.cumulative, nav.p_ned, self._segment)
            self._segment = self._point.segment
        return self._point

    def feature_values(self, nav: NavState) -> list[float]:
        pt = self._locate(nav)
        return [pt.cross, rewards.wrap_angle(nav.yaw - pt.tangent), float(nav.p_ned[2]) - pt.depth,
                self.length - pt.along]

    def reward(self, nav: NavState, action: np.ndarray) -> float:
        pt = self._locate(nav)
        progress, self._along = pt.along - self._along, pt.along
        return rewards.path_reward(progress, pt.cross, float(nav.p_ned[2]) - pt.depth, rewards.effort(action),
                                   self.w_cross, self.w_depth, self.w_effort)

    def terminated(self, nav: NavState) -> bool:
        pt = self._locate(nav)
        return pt.along >= self.length - self.end_tolerance or abs(pt.cross) > self.max_cross_track

    def info(self, nav: NavState) -> dict[str, Any]:
        pt = self._locate(nav)
        return {"cross_track": pt.cross, "along_track": pt.along, "segment": pt.segment}


#: the shipped tasks by name (the environment's ``task=`` option)
TASKS: dict[str, type[Task]] = {cls.name: cls for cls in (Task, StationKeeping, PathFollowing, DepthHold)}


def _dp_setpoint(scenario: Any) -> dict[str, Any]:
    """The setpoint of the scenario's first DP module entry (as written; empty without one)."""
    entry = dp_entry(scenario) or {}
    return dict(entry.get("setpoint") or entry.get("params", {}).get("setpoint") or {})


def dp_entry(scenario: Any) -> dict[str, Any] | None:
    """The first ``type: dp`` entry of a scenario's control section (None without one)."""
    control = scenario.config.control
    for entry in (control.modules if control is not None else []):
        if entry.get("type") == "dp":
            return dict(entry)
    return None
