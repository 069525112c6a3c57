"""Step rate of the Gymnasium environment against stepping the simulation directly, in one process.

``bulletrov/StationKeeping-v0`` (``dp_current``: dt = 0.01 s, a 10 Hz action period, so 10 physics
steps per env step), 1000 env steps (100 s simulated) per repeat, pre-drawn random actions; the best
and the median of interleaved repeats (the best is the figure on a loaded machine: other processes
only ever add time), the process pinned to one core. Prints:

- env steps/s through ``gymnasium.make`` (its order and passive-checker wrappers), and of the bare env;
- the same physics steps driven directly: ``sim.set_rpm(rpm); sim.step(10)`` per period on the env's
  own simulation, and ``sim.step(10000)`` in one call, and the shipped scenario run as a user would
  (``Simulation.from_file("dp_current")``, its DP module ticking at 10 Hz), with the env's ratio to each
  (best to best, median to median);
- the wrench action (the thrust allocator once per period) and the DP module as the policy.

    python benchmarks/gym_env.py [--repeats 15] [--cpu 0]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from typing import Callable

import gymnasium as gym
import numpy as np

import bulletrov.gym  # noqa: F401  (registers the environments)
from bulletrov import Simulation
from bulletrov.gym import DPPolicy

PERIODS = 1000  # 100 s of dp_current at 10 Hz per repeat


def timed(fn: Callable[[], None]) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--cpu", type=int, default=0, help="the core to pin the process to (-1: no pinning)")
    args = ap.parse_args()
    if args.cpu >= 0 and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {args.cpu})
    actions = np.random.default_rng(0).uniform(-1, 1, (PERIODS, 5)).astype(np.float32)
    wrenches = np.random.default_rng(0).uniform(-1, 1, (PERIODS, 6)).astype(np.float32)
    env = gym.make("bulletrov/StationKeeping-v0")
    bare = env.unwrapped
    wenv = gym.make("bulletrov/StationKeeping-v0", action="wrench")
    shipped = Simulation.from_file("dp_current", keep=False)
    sim = bare.sim
    rpm = actions * bare.max_rpm

    def episode(e: gym.Env, acts: np.ndarray) -> Callable[[], None]:
        def go() -> None:
            e.reset(seed=0)
            for a in acts:
                e.step(a)
        return go

    def dp_episode() -> None:
        obs, _ = env.reset(seed=0)
        policy = DPPolicy(env)
        for _ in range(PERIODS):
            obs = env.step(policy(obs))[0]

    def direct_periods() -> None:
        sim.reset(seed=0)
        for r in rpm:
            sim.set_rpm(r)
            sim.step(10)

    def direct_one_call() -> None:
        sim.reset(seed=0)
        sim.set_rpm(rpm[0])
        sim.step(10 * PERIODS)

    def shipped_run() -> None:
        shipped.reset(seed=0)
        shipped.step(10 * PERIODS)

    cases = {"env (gymnasium.make)": episode(env, actions), "env (unwrapped)": episode(bare, actions),
             "direct: set_rpm + step(10) per period": direct_periods, f"direct: step({10 * PERIODS}) in one call": direct_one_call,
             "shipped dp_current with its DP module": shipped_run, "env, wrench action": episode(wenv, wrenches),
             "env, DPPolicy as the policy": dp_episode}
    for fn in cases.values():  # warm
        fn()
    times: dict[str, list[float]] = {k: [] for k in cases}
    order = list(cases)
    for r in range(args.repeats):  # interleaved, each case in every position of the round in turn
        for k in order[r % len(order):] + order[:r % len(order)]:
            times[k].append(timed(cases[k]))
    best = {k: min(v) for k, v in times.items()}
    med = {k: statistics.median(v) for k, v in times.items()}
    ref = "env (gymnasium.make)"
    pinned = f"pinned to core {args.cpu}" if args.cpu >= 0 else "not pinned"
    print(f"bulletrov gym benchmark: {PERIODS} periods of 10 physics steps (dt 0.01 s, 10 Hz actions), best and "
          f"median of {args.repeats} interleaved repeats, {pinned}")
    print(f"  {'':<40} {'best us/period':>14} {'steps/s':>8} {'median':>8} {'steps/s':>8}")
    for k in times:
        ratio = ""
        if k.startswith(("direct", "shipped")):
            ratio = f"  env / this: best {best[ref] / best[k]:.2f}x, median {med[ref] / med[k]:.2f}x"
        print(f"  {k:<40} {best[k] * 1e6 / PERIODS:14.1f} {PERIODS / best[k]:8.0f} {med[k] * 1e6 / PERIODS:8.1f} "
              f"{PERIODS / med[k]:8.0f}{ratio}")
    for e in (env, wenv):
        e.close()
    shipped.close()


if __name__ == "__main__":
    main()
