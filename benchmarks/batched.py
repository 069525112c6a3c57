"""Speed of the batched engine and of its vector environment, in one process (prints figures).

- the bare kernel: vehicle physics steps per second of ``BatchedEngine.advance`` (Minerva, dt 0.01 s,
  100 steps per call, random commands), over N;
- the vector environment: env steps per second of ``gymnasium.make_vec("bulletrov/StationKeeping-v0",
  num_envs=N, vectorization_mode="vector_entry_point")`` (10 Hz actions, 100 Hz physics: 10 physics
  steps per env step; pre-drawn random actions, autoresets included), over N;
- both on 1 and 2 threads (``numba.set_num_threads``), and the single env on the reference engine for
  comparison.

Each figure is the best and the median of ``--repeats`` timed repeats (the best is the figure on a
loaded machine: other processes only ever add time), and the rate per CPU-second of this process
(``time.process_time``: what the code costs, whatever else runs; with two threads it counts both,
so it is the rate per core); the load average is printed beside them.

    python benchmarks/batched.py [--repeats 5] [--sizes 1,16,256,4096,65536] [--threads 1,2]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import gymnasium as gym
import numba
import numpy as np

import bulletrov.gym  # noqa: F401  (registers the environments)
from bulletrov.config import build_vehicle_model, load_scenario
from bulletrov.engines.batched import BatchedEngine
from bulletrov.state import make_state


def load() -> str:
    return "load average %.1f %.1f %.1f" % os.getloadavg()


def best_median(times: list[float]) -> tuple[float, float]:
    return min(times), statistics.median(times)


class Clock:
    """Wall and CPU time of a repeat."""

    def __enter__(self) -> "Clock":
        self.w, self.c = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc: object) -> None:
        self.wall, self.cpu = time.perf_counter() - self.w, time.process_time() - self.c


def kernel_rate(n: int, repeats: int, steps: int = 100) -> tuple[float, float, float]:
    sc = load_scenario("dp_current")
    model = build_vehicle_model(sc.vehicle, sc.config.environment)
    eng = BatchedEngine(model, n, 0.01, (0.05, 0.0, 0.0))
    eng.reset(make_state(np.array([0.0, 0.0, 5.0]), np.zeros(3), np.zeros(6)))
    cmd = np.random.default_rng(0).uniform(-1, 1, (n, model.n_thrusters)) * model.thrusters.max_rpm
    eng.advance(cmd, None, 1)  # compiled (or loaded) before timing
    per = max(1, int(2e6 // (n * steps)))  # ~2 M vehicle steps per repeat
    times, cpu = [], []
    for _ in range(repeats):
        with Clock() as c:
            for _ in range(per):
                eng.advance(cmd, None, steps)
        times.append(c.wall / (per * steps * n))
        cpu.append(c.cpu / (per * steps * n))
    b, m = best_median(times)
    return 1.0 / b, 1.0 / m, 1.0 / min(cpu)


def env_rate(n: int, repeats: int) -> tuple[float, float, float]:
    venv = gym.make_vec("bulletrov/StationKeeping-v0", num_envs=n, vectorization_mode="vector_entry_point",
                        overrides={"simulation.duration": 60})
    venv.reset(seed=0)
    steps = max(5, min(1000, int(2e5 // n)))  # ~200,000 env steps per repeat (at most 1000 vector steps)
    actions = np.random.default_rng(0).uniform(-1, 1, (min(steps, 64), *venv.action_space.shape)).astype(np.float32)
    venv.step(actions[0])
    times, cpu = [], []
    for _ in range(repeats):
        with Clock() as c:
            for k in range(steps):
                venv.step(actions[k % len(actions)])
        times.append(c.wall / (steps * n))
        cpu.append(c.cpu / (steps * n))
    venv.close()
    b, m = best_median(times)
    return 1.0 / b, 1.0 / m, 1.0 / min(cpu)


def single_rate(repeats: int) -> tuple[float, float]:
    env = gym.make("bulletrov/StationKeeping-v0", engine="reference", overrides={"simulation.duration": 60})
    env.reset(seed=0)
    a = env.action_space.sample()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(200):
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()
        times.append((time.perf_counter() - t0) / 200)
    env.close()
    b, m = best_median(times)
    return 1.0 / b, 1.0 / m


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--sizes", default="1,16,256,4096,65536")
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--skip-env", action="store_true")
    args = ap.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    threads = [int(t) for t in args.threads.split(",")]
    print(f"{os.cpu_count()} cores, numba {numba.__version__}, threading layer at most {numba.config.NUMBA_NUM_THREADS} "
          f"threads; {load()}")
    b, m = single_rate(args.repeats)
    print(f"single env, reference engine: {b:,.0f} env steps/s (median {m:,.0f})")
    for t in threads:
        numba.set_num_threads(t)
        for n in sizes:
            b, m, c = kernel_rate(n, args.repeats)
            print(f"threads {t}  N {n:>6}  kernel  {b / 1e6:7.2f} M vehicle-steps/s (median {m / 1e6:.2f}; "
                  f"{c / 1e6:.2f} M per CPU-second)   {load()}", flush=True)
        if args.skip_env:
            continue
        for n in sizes:
            b, m, c = env_rate(n, args.repeats)
            print(f"threads {t}  N {n:>6}  env     {b:12,.0f} env steps/s (median {m:,.0f}; {c:,.0f} per "
                  f"CPU-second)   {load()}", flush=True)


if __name__ == "__main__":
    main()
