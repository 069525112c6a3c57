"""Train a station-keeping policy for the BlueROV2 Heavy with PPO on the batched vector environment,
then fly it in the full Bullet simulation (sim to sim).

    pip install torch==2.13.0 stable-baselines3      # CPU torch (see the README of this folder)
    python examples/learning/train_station_keeping.py [--envs 256] [--steps 2000000] [--out runs/ppo_sk]

Training: ``bluerov2_dp_current`` (the benchmark BlueROV2 Heavy, 0.1 m/s current from the south) as
``bulletrov/ScenarioEnv-v0`` with the ``station_keeping`` task, 20 s episodes, ``--envs`` sub-environments
on the batched engine, the vehicle randomised per episode (mass, buoyancy, added mass, damping,
thruster gains, current direction and strength). Stable-Baselines3's PPO takes its own VecEnv API:
:class:`SB3Adapter` wraps the Gymnasium vector environment (same-step autoreset, which is what SB3
expects: ``terminal_observation`` in the info). Then :func:`fly` runs the policy on the Bullet engine
for 60 s (``gym.make``, one environment) and prints how far from the setpoint it stayed.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

import bulletrov.gym  # noqa: F401  (registers the environments)

SCENARIO = "bluerov2_dp_current"
RANDOMIZE = {"mass": "normal(0, 0.3)", "buoyancy": "uniform(-1, 1)", "added_mass_scale": "uniform(0.8, 1.2)",
             "damping_scale": "uniform(0.8, 1.2)", "thruster_gain": "normal(1, 0.05)",
             "current_ned": ["uniform(-0.05, 0.05)", "uniform(-0.1, 0.1)", 0]}


class SB3Adapter(VecEnv):
    """A Gymnasium VectorEnv (same-step autoreset) as Stable-Baselines3's VecEnv."""

    def __init__(self, venv: gym.vector.VectorEnv) -> None:
        self.venv = venv
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self._actions: np.ndarray | None = None
        self._seed: int | None = None

    def reset(self) -> np.ndarray:
        obs, _ = self.venv.reset(seed=self._seed)
        self._seed = None
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.float32)

    def step_wait(self):  # type: ignore[no-untyped-def]
        obs, rewards, terminated, truncated, infos = self.venv.step(self._actions)
        dones = terminated | truncated
        out = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(dones):
            out[i] = {"terminal_observation": infos["final_obs"][i], "TimeLimit.truncated": bool(truncated[i])}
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


def train(envs: int, steps: int, out: Path) -> tuple[PPO, VecNormalize, float]:
    venv = gym.make_vec("bulletrov/ScenarioEnv-v0", num_envs=envs, vectorization_mode="vector_entry_point",
                        scenario=SCENARIO, task="station_keeping", autoreset_mode="SameStep",
                        overrides={"simulation.duration": 20, "randomize": RANDOMIZE})
    env = VecNormalize(SB3Adapter(venv), norm_obs=True, norm_reward=True, clip_obs=10.0)
    env.seed(0)
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=4096, n_epochs=5, learning_rate=3e-4, gamma=0.99,
                gae_lambda=0.95, ent_coef=0.0, policy_kwargs={"net_arch": [64, 64]}, device="cpu", seed=0,
                verbose=1)
    t0 = time.perf_counter()
    model.learn(total_timesteps=steps)
    minutes = (time.perf_counter() - t0) / 60.0
    out.mkdir(parents=True, exist_ok=True)
    model.save(out / "ppo_station_keeping")
    env.save(str(out / "vecnormalize.pkl"))
    env.close()
    return model, env, minutes


def fly(model: PPO, norm: VecNormalize, seconds: float = 60.0) -> tuple[float, float]:
    """The policy on the Bullet engine (the scenario's sensors run too), ``seconds`` of the scenario:
    (largest, final) distance from the setpoint [m] over the last half."""
    env = gym.make("bulletrov/ScenarioEnv-v0", scenario=SCENARIO, task="station_keeping", engine="bullet",
                   overrides={"simulation.duration": seconds})
    obs, info = env.reset(seed=0)
    distances = []
    done = False
    while not done:
        a, _ = model.predict(norm.normalize_obs(obs[None, :]), deterministic=True)
        obs, _, terminated, truncated, info = env.step(a[0])
        distances.append(info["distance"])
        done = terminated or truncated
    env.close()
    half = distances[len(distances) // 2:]
    return float(max(half)), float(distances[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--envs", type=int, default=256)
    ap.add_argument("--steps", type=int, default=2_000_000)
    ap.add_argument("--out", type=Path, default=Path("runs/ppo_station_keeping"))
    args = ap.parse_args()
    model, norm, minutes = train(args.envs, args.steps, args.out)
    norm.training = False
    worst, final = fly(model, norm)
    print(f"trained {args.steps:,} env steps in {minutes:.1f} min on {args.envs} sub-environments; in the Bullet "
          f"simulation, 60 s against the current: at most {worst:.3f} m from the setpoint over the last 30 s, "
          f"{final:.3f} m at the end")


if __name__ == "__main__":
    main()
