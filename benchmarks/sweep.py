"""Throughput of a sweep with 1 and 2 local Dask workers (the embedded cluster of ``bulletrov batch``).

Prints, as medians of interleaved repeats on this machine:
- the steady throughput (runs/s) of ``--runs`` DP runs (``dp_current``, ``--duration`` s simulated
  each) on a local cluster of 1 and of 2 worker processes, the cluster started and warm (its workers
  have imported bulletrov and run once), and the ratio 2 workers / 1 (target: at least 1.7);
- the same runs on a plain process pool of 1 and 2 processes (no Dask): the parallelism the machine
  gives at the moment (on a shared machine, the other load caps both ratios alike);
- the whole ``bulletrov batch`` command (cluster start-up, validation, report plots included) for the
  same sweep with ``--jobs 1`` and ``--jobs 2``.

    python benchmarks/sweep.py [--runs 16] [--duration 60] [--repeats 3]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time

from bulletrov.batch import dask_exec
from bulletrov.batch.task import RunSpec
from bulletrov.config import load_scenario
from bulletrov.config.loading import read_yaml


def specs(runs: int, duration: float) -> list[tuple[int, RunSpec]]:
    file = load_scenario("dp_current").file
    raw = read_yaml(file)
    return [(i, RunSpec(raw, str(file), (f"simulation.duration={duration:g}",
                                         f"environment.current_ned.1={0.1 * i / runs:g}")))
            for i in range(runs)]


def throughput(client, work: list[tuple[int, RunSpec]]) -> float:  # type: ignore[no-untyped-def]
    """runs/s of one sweep of ``work`` on the client's cluster."""
    t0 = time.perf_counter()
    rows = [r for _, r in dask_exec.run_all(client, work)]
    dt = time.perf_counter() - t0
    assert all(r.row["status"] == "ok" for r in rows), rows
    return len(rows) / dt


def pool_throughput(n: int, work: list[tuple[int, RunSpec]]) -> float:
    """runs/s of ``work`` on a process pool of ``n`` (warm: each process has run once)."""
    import concurrent.futures
    import multiprocessing

    from bulletrov.batch.task import run_task

    with concurrent.futures.ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("fork")) as pool:
        list(pool.map(run_task, [s for _, s in work[:2 * n]]))
        t0 = time.perf_counter()
        rows = list(pool.map(run_task, [s for _, s in work]))
        return len(rows) / (time.perf_counter() - t0)


def command(jobs: int, runs: int, duration: float, out: str) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "bulletrov", "batch", "dp_current", "--set",
                    f"simulation.duration={duration:g}", "--vary", "environment.current_ned.1=uniform(0, 0.1)",
                    "--samples", str(runs), "--jobs", str(jobs), "--out", out, "--no-progress"],
                   check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=16)
    ap.add_argument("--duration", type=float, default=60.0, help="simulated seconds per run")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    work = specs(args.runs, args.duration)
    conns = {n: dask_exec.connect(None, n) for n in (1, 2)}
    clients = {n: c.client for n, c in conns.items()}
    rates: dict[int, list[float]] = {1: [], 2: []}
    try:
        for n, c in clients.items():  # warm: every worker imports bulletrov and runs once
            c.wait_for_workers(n)
            throughput(c, work[:2 * n])
        for _ in range(args.repeats):
            for n, c in clients.items():
                rates[n].append(throughput(c, work))
    finally:
        for c in conns.values():
            c.close()
    med = {n: statistics.median(v) for n, v in rates.items()}
    print(f"{args.runs} runs of dp_current, {args.duration:g} s simulated each, medians of {args.repeats}:")
    for n in (1, 2):
        print(f"  {n} worker{'s' if n > 1 else ' '}: {med[n]:.2f} runs/s  (repeats: "
              f"{', '.join(f'{x:.2f}' for x in rates[n])})")
    print(f"  ratio 2 / 1: {med[2] / med[1]:.2f}x")
    pool: dict[int, list[float]] = {1: [], 2: []}
    for _ in range(args.repeats):
        for n in (1, 2):
            pool[n].append(pool_throughput(n, work))
    pm = {n: statistics.median(v) for n, v in pool.items()}
    print(f"  plain process pool, same runs: 1 process {pm[1]:.2f} runs/s, 2 processes {pm[2]:.2f} runs/s, "
          f"ratio {pm[2] / pm[1]:.2f}x")
    with tempfile.TemporaryDirectory() as d:
        walls: dict[int, list[float]] = {1: [], 2: []}
        for i in range(args.repeats):
            for n in (1, 2):
                walls[n].append(command(n, args.runs, args.duration, f"{d}/b{n}_{i}"))
    for n in (1, 2):
        w = statistics.median(walls[n])
        print(f"  bulletrov batch --jobs {n}: {w:.2f} s for {args.runs} runs ({args.runs / w:.2f} runs/s whole command)")


if __name__ == "__main__":
    main()
