"""Camera frames per second end to end: the run loop with the camera taking a frame every physics step
and its files written in a run folder (``bulletrov run --out``), against the same run without the
camera, in this process.

The scenario is ``scenarios/seabed_camera.yaml`` (the default seabed, ocean water, lamps, auto
exposure) with its camera replaced by one of each size at ``rate = 1 / dt``. Per size and file set
(``png``: the RGB PNG only; ``shipped``: PNG, 16-bit range PNG and MP4 as the shipped scenario writes)
it prints the median over ``--repeats`` runs of

    frames / (wall time of the run with the camera - wall time of the same run without it)

the wall time being that of ``Simulation.run()`` (the files finished), the scene built before. Only
the public API is used, so the same script measures an older checkout in the same way.

    python benchmarks/imaging.py [--frames 60] [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from bulletrov.simulation import Simulation

SETS = {"png": {"png": True, "video": False, "depth_image": False},
        "shipped": {"png": True, "video": True, "depth_image": True}}


def wall(out: Path, frames: int, camera: dict | None) -> float:
    dt = 0.01
    sensors = [] if camera is None else [{"type": "camera", "name": "front", "mount": "camera", "rate": 1 / dt,
                                          "water": "ocean", "lamps": {"power": 0.6, "range": 4.0}, **camera}]
    sim = Simulation.from_file("seabed_camera", {"simulation.duration": frames * dt, "simulation.dt": dt,
                                                 "sensors": sensors, "output.plots": False}, out=out)
    with sim:
        t0 = time.perf_counter()
        sim.run()
        return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--sizes", default="320x240,640x480")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        runs = iter(range(1 << 30))

        def out() -> Path:
            return Path(d) / f"run{next(runs)}"

        wall(out(), 5, {"width": 64, "height": 48})  # the kernels and GL once before the clock
        print(f"camera end to end over the default seabed: {args.frames} frames a run, median of {args.repeats} runs")
        for size in args.sizes.split(","):
            w, h = (int(v) for v in size.split("x"))
            for name, files in SETS.items():
                per_frame, base = [], []
                for _ in range(args.repeats):  # interleaved: the machine's load affects both alike
                    b = wall(out(), args.frames, None)
                    c = wall(out(), args.frames, {"width": w, "height": h, **files})
                    base.append(b)
                    per_frame.append((c - b) / args.frames)
                f = statistics.median(per_frame)
                print(f"  {w}x{h} {name:8s}: {f * 1e3:6.2f} ms a frame ({1 / f:6.1f} frames/s); "
                      f"runs {', '.join(f'{x * 1e3:.1f}' for x in sorted(per_frame))} ms; "
                      f"loop without camera {statistics.median(base) * 1e3:.0f} ms a run")


if __name__ == "__main__":
    main()
