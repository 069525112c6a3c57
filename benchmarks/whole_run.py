"""What a user waits for: the whole ``bulletrov run`` command, against a bare PyBullet loop.

Prints, as medians of interleaved repeats on this machine:
- the bare PyBullet loop (two state reads, a force, a torque, a step) for 60 000 steps, in this process;
- ``bulletrov run demo`` of 1 s and of 600 s simulated (default outputs: every row, plot.png), each
  a fresh process with warm kernel caches; the extra wall time of the 600 s run over the 1 s run and
  its ratio to the bare loop (target: within 4x, aiming for 3x). The 1 s run interprets its kernels
  (a short run: see bulletrov/_jit.py), the 600 s run loads them compiled, so its extra includes
  loading numba; the extra over a 1 s run with compiled kernels too (``BULLETROV_JIT=1``) is the
  like-for-like cost of the 59 900 more steps and their outputs;
- the same with ``--no-plots``;
- the first compiled run after install (an empty kernel cache) against a warm one (1 s runs with
  ``BULLETROV_JIT=1``: a short run would not compile anything).

    python benchmarks/whole_run.py [--repeats 5] [--no-cold]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

from bulletrov.bench import bare_pybullet_loop


def command(duration: float, out: str, *extra: str, env: dict | None = None) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "bulletrov", "run", "demo", "--out", out, "--no-progress",
                    "--set", f"simulation.duration={duration:g}", *extra], check=True, stdout=subprocess.DEVNULL,
                   env=env)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--no-cold", action="store_true", help="skip the first-run (empty cache) measurement")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        compiled = {**os.environ, "BULLETROV_JIT": "1"}
        command(1, f"{d}/warm")  # warm the file system
        command(1, f"{d}/warm", env=compiled)  # and the kernel cache
        bare_pybullet_loop(2000)
        t: dict[str, list[float]] = {k: [] for k in ("bare", "1", "1c", "600", "1np", "600np")}
        for _ in range(args.repeats):
            t["bare"].append(bare_pybullet_loop(60000))
            t["1"].append(command(1, f"{d}/a"))
            t["1c"].append(command(1, f"{d}/e", env=compiled))
            t["600"].append(command(600, f"{d}/b"))
            t["1np"].append(command(1, f"{d}/c", "--no-plots"))
            t["600np"].append(command(600, f"{d}/d", "--no-plots"))
        m = {k: statistics.median(v) for k, v in t.items()}
        print(f"bulletrov whole-run benchmark, medians of {args.repeats} interleaved repeats")
        print(f"  bare PyBullet loop, 60000 steps:            {m['bare']:.3f} s")
        for label, a, b in (("default outputs", "1", "600"), ("--no-plots", "1np", "600np")):
            extra = m[b] - m[a]
            print(f"  {label:<16} 1 s run {m[a]:.2f} s, 600 s run {m[b]:.2f} s: extra {extra:.2f} s = "
                  f"{extra / m['bare']:.2f}x the bare loop")
            if a == "1":
                extra = m[b] - m["1c"]
                print(f"  {'':<16} 1 s run with compiled kernels {m['1c']:.2f} s: extra {extra:.2f} s = "
                      f"{extra / m['bare']:.2f}x the bare loop")
        if not args.no_cold:
            colds, warms = [], []
            for _ in range(2):
                with tempfile.TemporaryDirectory() as cache:
                    env = {**os.environ, "XDG_CACHE_HOME": cache, "BULLETROV_JIT": "1"}  # a run that compiles
                    colds.append(command(1, f"{d}/cold", env=env))
                    warms.append(command(1, f"{d}/cold", env=env))
            print(f"  first compiled run after install (empty kernel cache): {statistics.median(colds):.1f} s, "
                  f"then {statistics.median(warms):.2f} s: {statistics.median(colds) - statistics.median(warms):.1f} s "
                  f"of compiling")


if __name__ == "__main__":
    main()
