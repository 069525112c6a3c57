"""Policies that come with the environments: the scenario's own DP controller as a policy."""

from __future__ import annotations

from typing import Any

import numpy as np

from bulletrov.config.control import COMMON_KEYS
from bulletrov.control.controllers import DpController
from bulletrov.control.module import ModuleContext, NavState
from bulletrov.gym.env import ScenarioEnv
from bulletrov.gym.tasks import StationKeeping, dp_entry, nav_from_observation


class DPPolicy:
    """The DP module of eq. 4.24 (the scenario's ``type: dp`` entry, else defaults) as a policy: observation
    -> normalised action. It keeps its integrators: call :meth:`reset` after each ``env.reset()``."""

    def __init__(self, env: Any) -> None:
        u: ScenarioEnv = env.unwrapped
        if u.observation_mode != "state":
            raise ValueError("DPPolicy: needs observation='state' (it reads the 12 navigation states)")
        entry = dp_entry(u.scenario) or {"type": "dp"}
        params = {k: v for k, v in entry.items() if k not in COMMON_KEYS and k != "params"}
        params.update(entry.get("params") or {})
        if "setpoint" not in params and isinstance(u.task, StationKeeping):
            params["setpoint"] = {"position_ned": u.task.setpoint.tolist(), "heading_deg": float(np.degrees(u.task.heading))}
        self.params = params
        self.env = u
        self._context = ModuleContext(dt=u.sim.dt, n_thrusters=u.sim.model.n_thrusters, vehicle=u.sim.model,
                                      initial=NavState.from_state(u.sim.x0))
        self.reset()

    def reset(self) -> None:
        """A new episode: integrators empty, the clock at 0."""
        self.module = DpController("dp", self.params, self._context)
        self.t = 0.0

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        u = self.env
        out = self.module.step(self.t, {"nav": nav_from_observation(observation, self.t)})
        self.t += u.action_period
        if u.action_mode == "rpm":
            a = out["rpm"] / u.max_rpm
        else:
            a = np.divide(out["tau"], u.wrench_scale, out=np.zeros(6), where=u.wrench_scale > 0)
        return np.clip(a, -1.0, 1.0).astype(np.float32)
