"""Speed of several vehicles in one world against one vehicle alone, in one process.

Worlds of 1, 2 and 4 Minervas in open water (dt = 0.01 s, open loop on thrusters 4 and 5, 30 m
apart so that they do not touch), stepped through the step API (``Fleet.step``) without outputs, and
the single-vehicle ``demo`` through ``Simulation.step`` as the baseline; then the four-vehicle world
with a control system on every vehicle (LOS B lawn mowers) and the whole ``bulletrov run`` of the
four open-loop vehicles with its outputs (four timeseries at 10 Hz, summary, no plots). Interleaved
repeats; the best and the median (on a loaded machine the best is the figure: others only add time).

    python benchmarks/fleet.py [--steps 6000] [--repeats 7] [--cpu 0]
"""

from __future__ import annotations

import argparse
import copy
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bulletrov import Simulation
from bulletrov.config import load_any_dict
from bulletrov.fleet import Fleet

RPM = [0, 0, 0, 700, 1000]
LAWN_MOWER = {"thrusters": "rpm/path", "modules": [
    {"type": "planner", "rate": 1, "path": {"type": "lawn_mower", "length": 40, "width": 10, "legs": 4}},
    {"type": "waypoint_publisher", "rate": 10, "acceptance_radius": 2.0},
    {"type": "los_b", "rate": 10, "lookahead": 5.0, "kd": 1.0, "speed": 0.5, "acceptance_radius": 2.0},
    {"type": "path_controller", "rate": 10, "inputs": {"guidance": "guidance/los_b"}}]}


def world(n: int, control: bool = False, duration: float = 1e5) -> dict:
    entries = []
    for i in range(n):
        e = {"name": f"rov{i + 1}", "vehicle": "minerva",
             "initial": {"position_ned": [30.0 * (i // 2), 30.0 * (i % 2), 5.0]}}
        if control:
            e["control"] = copy.deepcopy(LAWN_MOWER)
        else:
            e["inputs"] = {"rpm": RPM}
        entries.append(e)
    return {"world": "open_water", "simulation": {"dt": 0.01, "duration": duration, "seed": 0},
            "output": {"rate": 10}, "vehicles": entries}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=6000, help="physics steps per timed repeat")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--cpu", type=int, default=0, help="the core to pin the process to (-1: no pinning)")
    args = ap.parse_args()
    if args.cpu >= 0 and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {args.cpu})
    n = args.steps
    single = Simulation.from_file("demo", overrides={"simulation.duration": 1e5}, keep=False)
    cases: dict[str, object] = {"1 vehicle, Simulation (demo)": single}
    for k in (1, 2, 4):
        cases[f"{k} vehicle{'s' if k > 1 else ''}, Fleet"] = Fleet(load_any_dict(world(k)), keep=False)
    cases["4 vehicles, Fleet, LOS B lawn mowers"] = Fleet(load_any_dict(world(4, control=True)), keep=False)
    for sim in cases.values():
        sim.step(10)  # type: ignore[attr-defined]  (kernels loaded, observers started)
    times: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(args.repeats):
        for name, sim in cases.items():
            t0 = time.perf_counter()
            sim.step(n)  # type: ignore[attr-defined]
            times[name].append((time.perf_counter() - t0) / n)
    base = min(times["1 vehicle, Simulation (demo)"])
    print(f"{n} steps of dt = 0.01 s per repeat, {args.repeats} repeats; us per step (best / median), "
          "real-time factor of the best, ratio of the best to one vehicle")
    for name, ts in times.items():
        best, med = min(ts), statistics.median(ts)
        print(f"  {name:40s} {best * 1e6:7.1f} / {med * 1e6:7.1f} us  {0.01 / best:6.0f}x real time  "
              f"{best / base:5.2f}x")
    for sim in cases.values():
        sim.close()  # type: ignore[attr-defined]
    # the whole command, outputs included
    with tempfile.TemporaryDirectory() as tmp:
        f = Path(tmp) / "four.yaml"
        import yaml

        f.write_text(yaml.safe_dump(world(4, duration=600.0)))
        walls = []
        for _ in range(3):
            t0 = time.perf_counter()
            out = subprocess.run([sys.executable, "-m", "bulletrov", "run", str(f), "--out", str(Path(tmp) / "o"),
                                  "--no-plots", "--no-progress"], capture_output=True, text=True, check=True)
            walls.append(time.perf_counter() - t0)
        print(f"  bulletrov run, 4 vehicles x 600 s, outputs, no plots: best {min(walls):.2f} s of wall time "
              f"({600 / min(walls):.0f}x real time for the whole command); the run's own line:\n    "
              f"{out.stdout.strip()}")


if __name__ == "__main__":
    main()
