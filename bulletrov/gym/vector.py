"""``BatchedScenarioEnv``: N copies of a scenario's environment as one ``gymnasium.vector.VectorEnv`` on the
batched engine (:class:`bulletrov.engines.batched.BatchedEngine`).

``gymnasium.make_vec("bulletrov/StationKeeping-v0", num_envs=4096, vectorization_mode="vector_entry_point")``
builds it. Sub-environment i is :class:`~bulletrov.gym.env.ScenarioEnv` on the reference engine: with
randomisation off it gives, bit for bit, the observations, rewards, terminations, truncations and infos
of ``SyncVectorEnv`` of ``gymnasium.make(id, engine="reference")`` for the same seeds and actions
(``reset(seed=s)`` seeds sub-environment i with s + i; an autoreset without a seed draws the next seed
from the sub-environment's own generator, as ``ScenarioEnv.reset`` does). The shipped tasks
``station_keeping`` and ``depth_hold`` are computed for all sub-environments at once; any other task
runs per sub-environment (one copy of it each).

What the batched engine cannot run is refused when the environment is made, with one ValueError
naming the reason: sensor observations, the ``wrench`` action, extra actuators (a tether), a current
that varies, the ``rk4`` integrator, a scheduled wrench.

``randomize:`` in the scenario (:mod:`bulletrov.gym.randomize`) draws each sub-environment's vehicle
parameters and current at each of its resets, from a stream of its seed, and reports them in its info
(``info["randomized"]``).
"""

from __future__ import annotations

import copy
from typing import Any, Mapping, Sequence

import gymnasium
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from bulletrov.control.module import NavState
from bulletrov.engines.batched import BatchedEngine
from bulletrov.frames import euler_from_quats, wrap_angles
from bulletrov.gym.env import ScenarioEnv, _make_task
from bulletrov.gym.randomize import Randomizer
from bulletrov.gym.tasks import DepthHold, StationKeeping, Task
from bulletrov.vehicle_run import LIMITS

SEED_BOUND = 2**31 - 1  #: ScenarioEnv.reset draws its seed below this when given none


class BatchedScenarioEnv(VectorEnv):
    """``num_envs`` sub-environments of :class:`~bulletrov.gym.env.ScenarioEnv` on the batched engine.

    Takes the options of ScenarioEnv (``scenario``, ``task``, ``task_kwargs``, ``overrides``, ``action``,
    ``action_period``, ``observation``; ``engine`` may only be ``batched`` or None), and
    ``autoreset_mode`` (Gymnasium's, default next-step), ``bottom_depth`` (a flat bottom at this depth
    [m] as a penalty contact; default open water, as the reference engine) and ``randomize``
    (False: ignore the scenario's ``randomize:``).
    """

    metadata: dict[str, Any] = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, scenario: str = "dp_current", task: str | Task = "station_keeping", *,
                 task_kwargs: Mapping[str, Any] | None = None,
                 overrides: Mapping[str, Any] | Sequence[str] | None = None, action: str = "rpm",
                 action_period: float = 0.1, observation: str = "state", engine: str | None = None,
                 render_mode: str | None = None, autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
                 bottom_depth: float | None = None, randomize: bool = True,
                 max_episode_steps: int | None = None) -> None:
        if int(num_envs) < 1:
            raise ValueError(f"num_envs: expected at least 1, got {num_envs!r}")
        if engine not in (None, "batched"):
            raise ValueError(f"engine: the vector environment runs the batched engine, got {engine!r} "
                             "(use vectorization_mode='sync' or 'async' for another engine)")
        if action != "rpm":
            raise ValueError(f"action: the batched engine takes action='rpm' (got {action!r}; 'wrench' needs the "
                             "thrust allocator per sub-environment: use vectorization_mode='sync')")
        if observation != "state":
            raise ValueError(f"observation: the batched engine has no sensors: use observation='state' (got "
                             f"{observation!r})")
        if max_episode_steps is not None:
            raise ValueError("max_episode_steps: episodes end at the scenario's simulation.duration "
                             "(set it with overrides={'simulation.duration': ...})")
        self.autoreset_mode = autoreset_mode if isinstance(autoreset_mode, AutoresetMode) else \
            AutoresetMode(autoreset_mode)
        self.metadata = {"render_modes": [], "autoreset_mode": self.autoreset_mode}
        self.render_mode = render_mode
        self.num_envs = int(num_envs)
        #: the single environment the sub-environments are copies of (on the reference engine)
        self.template = ScenarioEnv(scenario, task, task_kwargs=task_kwargs, overrides=overrides, action=action,
                                    action_period=action_period, observation=observation, engine="reference",
                                    render_mode=render_mode)
        t = self.template
        sim = t.sim
        why = _unsupported(t)
        if why:
            t.close()
            raise ValueError(f"scenario {t.scenario.label}: the batched engine cannot run it: {why}")
        self.single_observation_space = t.observation_space
        self.single_action_space = t.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.dt = float(sim.dt)
        self.period = int(t.period)  #: physics steps per action
        self.steps = int(sim.steps)  #: physics steps of an episode
        self.x0 = np.array(sim.x0, dtype=float)
        self.max_rpm = t.max_rpm
        self.model = sim.model
        self.wrench = np.array(sim.inputs.segments[0][2], dtype=float)  #: the scenario's constant wrench
        self.current_ned = np.array(sim.engine.current_ned, dtype=float)
        self.engine = BatchedEngine(sim.model, self.num_envs, self.dt, self.current_ned, bottom_depth)
        self._wrenches = np.tile(self.wrench, (self.num_envs, 1))
        self.randomizer: Randomizer | None = None
        spec = t.scenario.config.randomize if randomize else None
        if spec:
            self.randomizer = Randomizer(spec, sim.model, self.current_ned, label=t.scenario.label)
        self.task = t.task  #: the template's task (its setpoint, path)
        self._fast = type(t.task) in (StationKeeping, DepthHold)
        self._tasks: list[Task] = []
        if not self._fast:  # one copy of the task per sub-environment, set up on the template
            for _ in range(self.num_envs):
                tk = _make_task(task, task_kwargs) if isinstance(task, str) else copy.deepcopy(task)
                tk.setup(t)
                self._tasks.append(tk)
        self.k = np.zeros(self.num_envs, dtype=np.int64)  #: physics steps taken in each sub-environment
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._seeds = np.zeros(self.num_envs, dtype=np.int64)
        self._autoreset = np.zeros(self.num_envs, dtype=np.bool_)
        self._drawn: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        self._obs = np.zeros((self.num_envs, *self.single_observation_space.shape), np.float32)
        if isinstance(t.task, StationKeeping):
            self._max_d2 = t.task.max_distance * t.task.max_distance
        self.closed = False

    # -- gymnasium API ------------------------------------------------------------------------------
    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Every sub-environment (or those of ``options["reset_mask"]``) to the scenario's initial state;
        ``seed``: None, an int s (sub-environment i gets s + i) or one seed (or None) per sub-environment."""
        n = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"seed: expected {n} seeds (one per sub-environment), got {len(seeds)}")
        mask = np.ones(n, dtype=np.bool_)
        if options is not None and "reset_mask" in options:
            mask = np.asarray(options["reset_mask"], dtype=np.bool_)
            if mask.shape != (n,) or not mask.any():
                raise ValueError(f"options['reset_mask']: expected {n} booleans, at least one True")
        self._reset_envs(mask, seeds)
        self._autoreset[mask] = False
        obs = self._observe()
        infos = self._infos(mask, reset=mask)
        return obs.copy(), infos

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Hold each sub-environment's action for one control period (next-step autoreset: a
        sub-environment that ended on the previous step is reset instead, reward 0)."""
        n = self.num_envs
        a = np.asarray(actions, dtype=float)
        if a.shape != self.action_space.shape or not np.isfinite(a).all():
            raise ValueError(f"actions: expected {self.action_space.shape} finite values in [-1, 1], got shape "
                             f"{a.shape}")
        a = a.clip(-1.0, 1.0)
        rewards = np.zeros(n)
        terminated = np.zeros(n, dtype=np.bool_)
        truncated = np.zeros(n, dtype=np.bool_)
        resetting = self._autoreset.copy() if self.autoreset_mode == AutoresetMode.NEXT_STEP else \
            np.zeros(n, dtype=np.bool_)
        if self.autoreset_mode == AutoresetMode.DISABLED and self._autoreset.any():
            raise ValueError("step: sub-environments ended and were not reset (autoreset_mode disabled: call "
                             "reset(options={'reset_mask': ...}))")
        stepping = ~resetting
        if resetting.any():
            self._reset_envs(resetting, [None] * n)
        diverged = np.zeros(n, dtype=np.bool_)
        if stepping.any():
            rpm = a * self.max_rpm
            take = np.minimum(self.period, self.steps - self.k)
            for m in np.unique(take[stepping]):
                act = stepping & (take == m)
                if m > 0:
                    self.engine.advance(rpm, self._wrenches, int(m), act)
            self.k[stepping] += take[stepping]
            diverged = stepping & _unphysical(self.engine.x)
        obs = self._observe()
        if stepping.any():
            r, term = self._reward_terminated(a)
            rewards = np.where(stepping, r, 0.0)
            terminated = stepping & (term | diverged)
            truncated = stepping & ~terminated & (self.k >= self.steps)
        infos = self._infos(stepping | resetting, reset=resetting, diverged=diverged)
        if self.autoreset_mode == AutoresetMode.SAME_STEP:
            done = terminated | truncated
            if done.any():
                infos["final_obs"] = np.full(n, None, dtype=object)
                for i in np.flatnonzero(done):
                    infos["final_obs"][i] = obs[i].copy()
                final = self._infos(done, reset=np.zeros(n, dtype=np.bool_), diverged=diverged)
                infos["final_info"], infos["_final_info"], infos["_final_obs"] = final, done.copy(), done.copy()
                self._reset_envs(done, [None] * n)
                obs = self._observe()
                fresh = self._infos(done, reset=done)
                for key, value in fresh.items():
                    if key in infos and not key.startswith("_") and isinstance(value, np.ndarray):
                        infos[key] = np.where(done, value, infos[key])
                    elif key not in infos:
                        infos[key] = value
        self._autoreset = terminated | truncated
        return obs.copy(), rewards, terminated, truncated, infos

    def close_extras(self, **kwargs: Any) -> None:
        self.template.close()

    # -- glue ---------------------------------------------------------------------------------------
    def _reset_envs(self, mask: np.ndarray, seeds: Sequence[int | None]) -> None:
        """ScenarioEnv.reset of the sub-environments in ``mask``: the seed, the draws, the state."""
        idx = np.flatnonzero(mask)
        for i in idx:
            s = seeds[i]
            if s is not None:
                self._rngs[i] = seeding.np_random(int(s))[0]
            elif self._rngs[i] is None:
                self._rngs[i] = seeding.np_random(None)[0]
            rng = self._rngs[i]
            assert rng is not None
            self._seeds[i] = int(s) if s is not None else int(rng.integers(SEED_BOUND))
            if self.randomizer is not None:
                self._drawn[i] = self.randomizer.apply(self.engine, int(i), int(self._seeds[i]))
        self.engine.reset(self.x0, mask)
        self.k[mask] = 0
        if not self._fast:
            for i in idx:
                self._tasks[i].reset(self.template)

    def _navs(self, i: int) -> NavState:
        return NavState.from_state(self.engine.x[i], float(self.k[i] * self.dt))

    def _observe(self) -> np.ndarray:
        x = self.engine.x
        if not self._fast:  # one NavState per sub-environment and state, as the single env has
            self._nav_now = [self._navs(i) for i in range(self.num_envs)]
            for i in range(self.num_envs):
                self._obs[i] = self._tasks[i].observation(self._nav_now[i])
            return self._obs
        eul = euler_from_quats(np.ascontiguousarray(x[:, 3:7]))
        self._euler = eul
        o = self._obs
        o[:, 0:3] = x[:, 0:3]
        o[:, 3:6] = eul
        o[:, 6:12] = x[:, 7:13]
        if isinstance(self.task, StationKeeping):
            e = np.empty((self.num_envs, 4))
            e[:, 0:3] = x[:, 0:3] - self.task.setpoint
            e[:, 3] = wrap_angles(np.ascontiguousarray(eul[:, 2] - self.task.heading))
            self._error = e
            o[:, 12:16] = e
        else:
            self._depth_error = x[:, 2] - self.task.depth
            o[:, 12] = self._depth_error
        return o

    def _reward_terminated(self, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rewards and task terminations of the period just held (after :meth:`_observe`)."""
        if not self._fast:
            r = np.zeros(self.num_envs)
            term = np.zeros(self.num_envs, dtype=np.bool_)
            for i in range(self.num_envs):
                nav = self._nav_now[i]
                r[i] = float(self._tasks[i].reward(nav, a[i]))
                term[i] = bool(self._tasks[i].terminated(nav))
            return r, term
        eff = np.zeros(self.num_envs)  # rewards.effort: the squares summed in order from 0.0
        for j in range(a.shape[1]):
            eff = eff + a[:, j] * a[:, j]
        eff = eff / a.shape[1]
        tk = self.task
        if isinstance(tk, StationKeeping):
            e = self._error
            d2 = (e[:, 0] * e[:, 0] + e[:, 1] * e[:, 1]) + e[:, 2] * e[:, 2]
            self._d2 = d2
            r = -((np.sqrt(d2) + tk.w_heading * np.abs(e[:, 3])) + tk.w_effort * eff)
            return r, d2 > self._max_d2
        assert isinstance(tk, DepthHold)
        de = self._depth_error
        r = -((np.abs(de) + tk.w_heave * np.abs(self.engine.x[:, 9])) + tk.w_effort * eff)
        return r, np.abs(de) > tk.max_error

    def _task_infos(self, mask: np.ndarray) -> dict[str, np.ndarray]:
        if not self._fast:
            out: dict[str, np.ndarray] = {}
            for i in np.flatnonzero(mask):
                for key, value in self._tasks[i].info(self._nav_now[i]).items():
                    if key not in out:
                        out[key] = np.zeros(self.num_envs, dtype=type(value))
                    out[key][i] = value
            return out
        if isinstance(self.task, StationKeeping):
            e = self._error
            d2 = (e[:, 0] * e[:, 0] + e[:, 1] * e[:, 1]) + e[:, 2] * e[:, 2]
            return {"distance": np.sqrt(d2), "heading_error": e[:, 3].copy()}
        return {"depth_error": self._depth_error.copy()}

    def _infos(self, mask: np.ndarray, reset: np.ndarray, diverged: np.ndarray | None = None) -> dict[str, Any]:
        """The infos of the sub-environments in ``mask``, batched as Gymnasium's vector environments do
        (each key an array over the sub-environments, ``_key`` the mask of those that have it); those in
        ``reset`` carry their reset info (t, seed, the task's figures, the randomised parameters)."""
        infos: dict[str, Any] = {}
        if not mask.any():
            return infos
        n = self.num_envs

        def put(key: str, values: np.ndarray, where: np.ndarray) -> None:
            arr = np.zeros(n, dtype=values.dtype) if values.ndim == 1 else np.zeros_like(values)
            arr[where] = values[where]
            infos[key], infos["_" + key] = arr, where.copy()

        if diverged is not None and (diverged & mask).any():
            d = np.full(n, None, dtype=object)
            for i in np.flatnonzero(diverged & mask):
                d[i] = "the state left its physical bounds (non-finite, or beyond bulletrov.simulation.LIMITS)"
            infos["diverged"], infos["_diverged"] = d, diverged & mask
        put("t", self.k * self.dt, mask)
        if reset.any():
            put("seed", self._seeds.copy(), reset)
        for key, values in self._task_infos(mask).items():
            put(key, values, mask)
        if reset.any() and self.randomizer is not None:
            sub: dict[str, Any] = {}
            for name in self.randomizer.names:
                size = len(self.randomizer.laws[name])
                arr = np.zeros((n, size)) if size > 1 else np.zeros(n)
                for i in np.flatnonzero(reset):
                    arr[i] = self._drawn[i][name]
                sub[name], sub["_" + name] = arr, reset.copy()
            infos["randomized"], infos["_randomized"] = sub, reset.copy()
        return infos


def _unphysical(x: np.ndarray) -> np.ndarray:
    """Which of the (N, 13) states are non-finite or beyond :data:`bulletrov.vehicle_run.LIMITS`."""
    with np.errstate(invalid="ignore"):
        bad = ~np.isfinite(x).all(axis=1)
        bad |= (np.abs(x[:, 0:3]) > LIMITS["distance"]).any(axis=1)
        bad |= (np.abs(x[:, 7:10]) > LIMITS["speed"]).any(axis=1)
        bad |= (np.abs(x[:, 10:13]) > LIMITS["rate"]).any(axis=1)
    return bad


def _unsupported(env: ScenarioEnv) -> str:
    """Why the batched engine cannot run ``env``'s simulation ('' if it can)."""
    sim = env.sim
    cfg = sim.scenario.config
    if sim.engine.actuators:
        return "extra actuators (" + ", ".join(type(a).__name__ for a in sim.engine.actuators) + ")"
    if sim.current.varies:
        return "a current that varies (environment.current: profile or variation)"
    if getattr(cfg.simulation, "integrator", "euler") != "euler":
        return f"the {cfg.simulation.integrator} integrator (the batched engine integrates by Euler)"
    wrenches = {tuple(np.asarray(w, dtype=float)) for _, _, w in sim.inputs.segments}
    if len(wrenches) > 1:
        return "a scheduled wrench (inputs.schedule with wrench_body)"
    return ""


def make_vector(num_envs: int = 1, **kwargs: Any) -> BatchedScenarioEnv:
    """The vector entry point of the registered ids (``gymnasium.make_vec(..., vectorization_mode=
    "vector_entry_point")``)."""
    return BatchedScenarioEnv(num_envs, **kwargs)


__all__ = ["BatchedScenarioEnv", "make_vector", "gymnasium"]
