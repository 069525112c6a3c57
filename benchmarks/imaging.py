"""Camera frames per second end to end: the run loop with the camera taking a frame every physics step
and its files written in a run folder (``bulletrov run --out``), against the same run without the
camera, in this process.

The scenario is ``scenarios/seabed_camera.yaml`` (the default seabed, ocean water, lamps, auto
exposure) with its camera replaced by one of each size at ``rate = 1 / dt``. Per size and file set
(``png``: the RGB PNG only; ``shipped``: PNG, 16-bit range PNG and MP4 as the shipped scenario writes)
it prints the median over ``--repeats`` runs of

    frames / (wall time of the run with the camera - wall time of the same run without it)

the wall time being that of ``Simulation.run()`` (the files finished), the scene built before, and
beside it the processor time a frame costs (``time.process_time()`` of the same two runs: every
thread of the process, llvmpipe's and the image writer's included), which a loaded machine changes
far less than the wall time: two free cores give at best ``2 / cpu`` frames per second. Only the public
API is used, so the same script measures an older checkout in the same way. ``--floor`` adds what
llvmpipe needs at each size for nothing drawn: the clear and read back of the float RGBA image.

    python benchmarks/imaging.py [--frames 60] [--repeats 5] [--floor]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

from bulletrov.simulation import Simulation

SETS = {"png": {"png": True, "video": False, "depth_image": False},
        "shipped": {"png": True, "video": True, "depth_image": True}}


def wall(out: Path, frames: int, camera: dict | None) -> tuple[float, float]:
    dt = 0.01
    sensors = [] if camera is None else [{"type": "camera", "name": "front", "mount": "camera", "rate": 1 / dt,
                                          "water": "ocean", "lamps": {"power": 0.6, "range": 4.0}, **camera}]
    sim = Simulation.from_file("seabed_camera", {"simulation.duration": frames * dt, "simulation.dt": dt,
                                                 "sensors": sensors, "output.plots": False}, out=out)
    with sim:
        t0, c0 = time.perf_counter(), time.process_time()
        sim.run()
        return time.perf_counter() - t0, time.process_time() - c0


def floor(width: int, height: int, repeats: int = 30) -> tuple[float, float]:
    """(wall [s], processor time [s]) of a clear and read back of a float RGBA image of this size on a
    headless moderngl context (the camera's target; nothing drawn), medians."""
    import moderngl
    import numpy as np

    ctx = moderngl.create_standalone_context(backend="egl", require=330)
    fbo = ctx.framebuffer([ctx.texture((width, height), 4, dtype="f4")], ctx.depth_renderbuffer((width, height)))
    buf = np.empty((height, width, 4), dtype=np.float32)
    walls, cpus = [], []
    for _ in range(repeats + 1):
        t0, c0 = time.perf_counter(), time.process_time()
        fbo.use()
        fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        fbo.read_into(buf, components=4, dtype="f4")
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    ctx.release()
    return statistics.median(walls[1:]), statistics.median(cpus[1:])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--sizes", default="320x240,640x480")
    ap.add_argument("--floor", action="store_true", help="also the clear and read back alone at each size")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        runs = iter(range(1 << 30))

        def out() -> Path:
            return Path(d) / f"run{next(runs)}"

        wall(out(), 5, {"width": 64, "height": 48})  # the kernels and GL once before the clock
        print(f"camera end to end over the default seabed: {args.frames} frames a run, median of {args.repeats} runs "
              f"(load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
        for size in args.sizes.split(","):
            w, h = (int(v) for v in size.split("x"))
            if args.floor:
                fw, fc = floor(w, h)
                print(f"  {w}x{h} floor   : clear + read back {fw * 1e3:6.2f} ms wall, {fc * 1e3:.2f} ms processor")
            for name, files in SETS.items():
                per_frame, cpu, base = [], [], []
                for _ in range(args.repeats):  # interleaved: the machine's load affects both alike
                    b, bc = wall(out(), args.frames, None)
                    c, cc = wall(out(), args.frames, {"width": w, "height": h, **files})
                    base.append(b)
                    per_frame.append((c - b) / args.frames)
                    cpu.append((cc - bc) / args.frames)
                f, p = statistics.median(per_frame), statistics.median(cpu)
                print(f"  {w}x{h} {name:8s}: {f * 1e3:6.2f} ms a frame ({1 / f:6.1f} frames/s); "
                      f"runs {', '.join(f'{x * 1e3:.1f}' for x in sorted(per_frame))} ms; processor "
                      f"{p * 1e3:.1f} ms a frame (2 cores: {2 / p:.0f} frames/s at best); "
                      f"loop without camera {statistics.median(base) * 1e3:.0f} ms a run; "
                      f"load {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
