"""Train a station-keeping policy for the BlueROV2 Heavy with PPO on the batched vector environment,
then fly it in the full Bullet simulation (sim to sim).

    pip install torch==2.13.0 'bulletrov[learning]'    # CPU torch: see this folder's README
    python examples/learning/train_station_keeping.py                 # train (default seed 0), then fly
    python examples/learning/train_station_keeping.py --fly runs/ppo_station_keeping   # fly a saved policy

Training: ``bluerov2_dp_current`` (the benchmark BlueROV2 Heavy, 0.1 m/s current from the south) as
``bulletrov/ScenarioEnv-v0`` with the ``station_keeping`` task, 20 s episodes, ``--envs``
sub-environments on the batched engine, the vehicle randomised per episode (mass, buoyancy, added
mass, damping, thruster gains, CG, current direction and strength). Stable-Baselines3's PPO takes
its own VecEnv API: :class:`SB3Adapter` wraps the Gymnasium vector environment (same-step autoreset,
``terminal_observation`` in the info). Then :func:`fly` runs the policy for 60 s in the scenario on
the Bullet engine (``gym.make(..., engine="bullet")``: PyBullet's rigid body) and checks the
criterion: over the last 30 s the true distance from the setpoint stays below 0.2 m. The policy sees
the true state; ``--nav estimate`` flies it on an EKF's estimate from noisy sensors instead.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import bulletrov.gym  # noqa: F401  (registers the environments)
from bulletrov.config import load_scenario
from bulletrov.gym.tasks import dp_entry

try:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecNormalize
except ImportError as e:  # pragma: no cover - the message is the point
    sys.exit(f"{e.name} is missing: pip install torch==2.13.0 'bulletrov[learning]' (see examples/learning/README.md)")

SCENARIO = "bluerov2_dp_current"
EPISODE_S = 20.0  #: training episodes [s] (10 Hz actions: 200 steps)
FLIGHT_S, HOLD_S, LIMIT_M = 60.0, 30.0, 0.2  #: the criterion: the last HOLD_S of a FLIGHT_S flight within LIMIT_M
#: the vehicle drawn per training episode (docs/gymnasium.md, "Domain randomisation"); the nominal
#: vehicle is the benchmark BlueROV2 Heavy (11.5 kg), the scenario's current 0.1 m/s north
RANDOMIZE: dict[str, Any] = {
    "mass": "normal(0, 0.3)", "buoyancy": "uniform(-1, 1)", "added_mass_scale": "uniform(0.8, 1.2)",
    "damping_scale": "uniform(0.8, 1.2)", "thruster_gain": "normal(1, 0.05)",
    "cog_offset": [0, 0, "uniform(-0.005, 0.005)"],
    "current_ned": ["uniform(-0.1, 0.05)", "uniform(-0.1, 0.1)", 0],
}


class SB3Adapter(VecEnv):
    """A Gymnasium VectorEnv (same-step autoreset) as Stable-Baselines3's VecEnv; times its steps.

    The station-keeping task terminates an episode 10 m from the setpoint. Its reward is negative, so
    a plain termination would be a way out of the penalties (the agent learns to flee to 10 m); the
    adapter hands terminations to SB3 as time-limit truncations, so that PPO bootstraps the value of
    the state where the episode stopped (a bad one) instead of counting zero from there on.
    """

    def __init__(self, venv: gym.vector.VectorEnv) -> None:
        self.venv = venv
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self._actions: np.ndarray | None = None
        self._seed: int | None = None
        self.env_seconds = 0.0  #: wall time spent stepping the vector environment [s]
        self.reward_sum = self.distance_sum = 0.0  #: the task's rewards and distances [m] since the last progress line
        self.count = 0

    def reset(self) -> np.ndarray:
        obs, _ = self.venv.reset(seed=self._seed)
        self._seed = None
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.float32)

    def step_wait(self):  # type: ignore[no-untyped-def]
        t0 = time.perf_counter()
        obs, rewards, terminated, truncated, infos = self.venv.step(self._actions)
        self.env_seconds += time.perf_counter() - t0
        self.reward_sum += float(rewards.sum())
        self.distance_sum += float(infos["distance"].sum())
        self.count += rewards.size
        dones = terminated | truncated
        out: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(dones):  # bootstrap every end (see the class docstring)
            out[i] = {"terminal_observation": infos["final_obs"][i], "TimeLimit.truncated": True}
        return obs, rewards.astype(np.float32), dones, out

    def close(self) -> None:
        self.venv.close()

    def seed(self, seed: int | None = None):  # type: ignore[no-untyped-def]
        self._seed = seed
        return [seed]

    def get_attr(self, attr_name, indices=None):  # type: ignore[no-untyped-def]
        return [getattr(self.venv, attr_name, None)] * self.num_envs

    def set_attr(self, attr_name, value, indices=None) -> None:  # type: ignore[no-untyped-def]
        pass

    def env_method(self, method_name, *args, indices=None, **kwargs):  # type: ignore[no-untyped-def]
        return [None] * self.num_envs

    def env_is_wrapped(self, wrapper_class, indices=None):  # type: ignore[no-untyped-def]
        return [False] * self.num_envs


def train(envs: int, steps: int, seed: int, out: Path) -> dict[str, Any]:
    """PPO on ``envs`` batched sub-environments for ``steps`` env steps; saves the policy and the
    observation statistics in ``out``; returns the training figures (also in ``out/training.json``)."""
    # One torch thread: the batched engine's numba kernel takes both cores while it steps; a second
    # torch (OpenMP) thread spinning against it made training 3.7x slower on this 2-core machine.
    torch.set_num_threads(1)
    venv = gym.make_vec("bulletrov/ScenarioEnv-v0", num_envs=envs, vectorization_mode="vector_entry_point",
                        scenario=SCENARIO, task="station_keeping", autoreset_mode="SameStep",
                        overrides={"simulation.duration": EPISODE_S, "randomize": RANDOMIZE})
    adapter = SB3Adapter(venv)
    env = VecNormalize(adapter, norm_obs=True, norm_reward=True, clip_obs=10.0, gamma=0.99)
    env.seed(seed)
    n_steps = 32
    model = PPO("MlpPolicy", env, n_steps=n_steps, batch_size=envs * n_steps // 4, n_epochs=10,
                learning_rate=lambda remaining: 5e-4 * remaining,  # linear to 0 over the training
                gamma=0.99, gae_lambda=0.95, clip_range=0.2, ent_coef=0.0, max_grad_norm=0.5,
                policy_kwargs={"net_arch": [64, 64], "log_std_init": -1.0}, device="cpu", seed=seed, verbose=0)
    load0, wall0, cpu0 = os.getloadavg()[0], time.perf_counter(), time.process_time()
    model.learn(total_timesteps=steps, callback=Progress(adapter))
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    figures = {"seed": seed, "envs": envs, "env_steps": int(model.num_timesteps), "wall_s": round(wall, 1),
               "cpu_s": round(cpu, 1), "env_wall_s": round(adapter.env_seconds, 1),
               "load_average_1min": [round(load0, 1), round(os.getloadavg()[0], 1)]}
    out.mkdir(parents=True, exist_ok=True)
    model.save(out / "ppo_station_keeping")
    env.save(str(out / "vecnormalize.pkl"))
    (out / "training.json").write_text(json.dumps(figures, indent=1) + "\n")
    env.close()
    return figures


class Progress(BaseCallback):
    """Prints the env steps, the wall time, the mean reward and distance from the setpoint (over the
    sub-environments and steps since the last line), every 10 PPO updates."""

    def __init__(self, adapter: SB3Adapter) -> None:
        super().__init__()
        self.adapter, self.updates = adapter, 0

    def _on_training_start(self) -> None:
        self.t0 = time.perf_counter()

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        self.updates += 1
        if self.updates % 10 == 0:
            a, n = self.adapter, max(self.adapter.count, 1)
            print(f"  {self.num_timesteps:>10,} env steps  {time.perf_counter() - self.t0:6.0f} s  mean reward "
                  f"{a.reward_sum / n:7.3f}  mean distance {a.distance_sum / n:6.3f} m", flush=True)
            a.reward_sum = a.distance_sum = 0.0
            a.count = 0


#: ``--nav estimate``: the flight adds navigation sensors at their default noise (mounted where the
#: vehicle file says) and the EKF, over the flat seabed (20 m: the DVL's bottom lock), and the policy
#: sees the EKF's estimate instead of the truth (the distance is still measured on the truth)
SENSORS = [{"type": "usbl", "rate": 1}, {"type": "dvl", "rate": 5}, {"type": "depth", "rate": 10},
           {"type": "heading", "rate": 10}, {"type": "imu", "rate": 50}]
EKF = {"type": "ekf", "rate": 10, "sensors": [f"sensors/{s['type']}" for s in SENSORS]}


def fly(model_dir: Path, seconds: float = FLIGHT_S, nav: str = "truth", seed: int = 0) -> dict[str, Any]:
    """The saved policy in the scenario on the Bullet engine for ``seconds``, observing the true state
    (``nav="truth"``) or the EKF's estimate from the sensors (``"estimate"``, :data:`SENSORS`): the
    largest, final and mean distance of the true position from the setpoint [m] over the last ``HOLD_S``."""
    torch.set_num_threads(1)
    model = PPO.load(model_dir / "ppo_station_keeping", device="cpu")
    overrides: dict[str, Any] = {"simulation.duration": seconds}
    if nav == "estimate":
        dp = dp_entry(load_scenario(SCENARIO))  # kept: the task's setpoint (the env drops the controller)
        overrides.update({"world": "flat_seabed", "sensors": SENSORS, "control.modules": [dp, EKF]})
    env = gym.make("bulletrov/ScenarioEnv-v0", scenario=SCENARIO, task="station_keeping", engine="bullet",
                   overrides=overrides)
    norm = VecNormalize.load(str(model_dir / "vecnormalize.pkl"), _ObsOnly(env))
    norm.training = False
    obs, info = env.reset(seed=seed)
    t, distances, done = [], [], False
    wall0 = time.perf_counter()
    while not done:
        if nav == "estimate":  # the estimate's observation (before the EKF's first tick: the start it knows)
            msg = env.unwrapped.sim.bus.latest("nav/estimate")
            if msg is not None:
                obs = env.unwrapped.task.observation(msg.value)
        a, _ = model.predict(norm.normalize_obs(obs[None, :]), deterministic=True)
        obs, _, terminated, truncated, info = env.step(a[0])
        t.append(info["t"])
        distances.append(info["distance"])
        done = terminated or truncated
    env.close()
    tt, dd = np.array(t), np.array(distances)
    whole = tt[-1] >= seconds - 1e-6  # a flight cut short (10 m away) fails
    last = dd[tt >= tt[-1] - HOLD_S + 1e-9] if whole else dd
    result = {"nav": nav, "flight_s": float(tt[-1]), "max_last_m": float(last.max()), "final_m": float(dd[-1]),
              "mean_last_m": float(last.mean()), "flight_wall_s": round(time.perf_counter() - wall0, 1)}
    result["held"] = bool(whole and result["max_last_m"] < LIMIT_M)
    return result


def _ObsOnly(env: gym.Env) -> DummyVecEnv:
    """A stand-in VecEnv with ``env``'s spaces (VecNormalize.load wants one; only its statistics are used)."""
    return DummyVecEnv([lambda: _Spaces(env)])


class _Spaces(gym.Env):
    def __init__(self, env: gym.Env) -> None:
        self.observation_space, self.action_space = env.observation_space, env.action_space


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=f"Criterion: {FLIGHT_S:g} s in {SCENARIO} on the Bullet engine, the distance from the "
                                        f"setpoint below {LIMIT_M} m over the last {HOLD_S:g} s. Exit 0 when it holds "
                                        "(in every flight asked for), 1 when it does not, 2 on bad arguments.")
    ap.add_argument("--envs", type=int, default=512, help="sub-environments of the batched engine (default 512)")
    ap.add_argument("--steps", type=int, default=3_000_000, help="env steps to train (default 3,000,000)")
    ap.add_argument("--seed", type=int, default=0, help="seed of PPO and of the environments (default 0)")
    ap.add_argument("--out", type=Path, default=Path("runs/ppo_station_keeping"),
                    help="folder for the policy, its observation statistics and training.json "
                         "(default runs/ppo_station_keeping, relative to the current folder)")
    ap.add_argument("--fly", type=Path, metavar="MODEL_DIR", help="do not train: fly the policy saved in MODEL_DIR")
    ap.add_argument("--nav", choices=("truth", "estimate", "both"), default="truth",
                    help="what the policy sees in the flight: the true state (default: the criterion), the "
                         "EKF's estimate from noisy sensors (USBL, DVL, depth, heading, IMU), or one flight of each")
    ap.add_argument("--flight-seconds", type=float, default=FLIGHT_S, help=f"length of the flight (default {FLIGHT_S:g})")
    args = ap.parse_args(argv)
    if args.envs < 1 or args.steps < 1 or args.flight_seconds <= HOLD_S:
        ap.error(f"--envs and --steps must be positive, --flight-seconds above {HOLD_S:g}")
    if args.fly is not None and not (args.fly / "ppo_station_keeping.zip").is_file():
        print(f"{args.fly}: no ppo_station_keeping.zip (a folder written by this script's training)", file=sys.stderr)
        return 2
    model_dir = args.fly
    if model_dir is None:
        print(f"training: {args.envs} sub-environments, {args.steps:,} env steps, seed {args.seed}", flush=True)
        f = train(args.envs, args.steps, args.seed, args.out)
        print(f"trained {f['env_steps']:,} env steps in {f['wall_s'] / 60:.1f} min wall ({f['cpu_s'] / 60:.1f} min CPU; "
              f"stepping the environments {f['env_wall_s'] / 60:.1f} min of the wall time), load average "
              f"{f['load_average_1min'][0]} -> {f['load_average_1min'][1]}; saved in {args.out}", flush=True)
        model_dir = args.out
    flights = []
    for nav in (("truth", "estimate") if args.nav == "both" else (args.nav,)):
        r = fly(model_dir, args.flight_seconds, nav)
        flights.append(r)
        print(f"Bullet engine, {r['flight_s']:g} s against the current, the policy seeing the {nav}: over the last "
              f"{HOLD_S:g} s at most {r['max_last_m']:.3f} m from the setpoint (mean {r['mean_last_m']:.3f} m), "
              f"{r['final_m']:.3f} m at the end: {'held' if r['held'] else 'NOT held'} within {LIMIT_M} m", flush=True)
    if args.fly is None:
        (args.out / "flight.json").write_text(json.dumps(flights, indent=1) + "\n")
    return 0 if all(r["held"] for r in flights) else 1

if __name__ == "__main__":
    sys.exit(main())
