"""Camera and sonar frames per second, GL rasteriser against TinyRenderer, in this process.

The camera of ``scenarios/seabed_camera.yaml`` (its mount, the default seabed with rocks and the
pipeline, ocean water, lamps, auto exposure) flies its path; per renderer and image size it prints the
median over ``--frames`` frames of
- render: the frame with the underwater model and exposure (``CameraSensor.render``);
- end to end: the camera's whole sample, PNG written (``CameraSensor.sample`` with an output folder);
and the ratio GL / TinyRenderer; the processor time of a whole sample (every thread: llvmpipe's,
the image writer's), that of its files on a writer thread, and the render's phases (setup: clearing,
culling, uniforms; draw: the draw calls, where llvmpipe transforms and bins the triangles on the
calling thread; raster: llvmpipe's threads rasterising and shading; readback; pose + exposure: the
view, auto exposure and the uint8 image). Then the sonar (Oculus M750d-like: 512 beams x 512 bins, 1-40 m)
over the same seabed: the ping alone, and with its PNG and .npy written. The physics steps between
frames are not timed.

    python benchmarks/render.py [--frames 50] [--renderers gl tiny] [--sizes 320x240 640x480] [--no-sonar]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from bulletrov.config import load_scenario_dict
from bulletrov.resources import data_dir
from bulletrov.sensors.base import Truth
from bulletrov.simulation import Simulation


def _scenario(sensor: dict):  # type: ignore[no-untyped-def]
    raw = yaml.safe_load((data_dir("scenarios") / "seabed_camera.yaml").read_text())
    raw["sensors"] = [sensor]
    return load_scenario_dict(raw)


def _frames(sim: Simulation, n: int, every: int, call) -> list[float]:  # type: ignore[no-untyped-def]
    sensor = sim.sensors[0]
    times = []
    for _ in range(n):
        sim.step(every)
        truth = Truth(sim.t, sim.engine.sample(np.zeros(sim.model.n_thrusters), np.zeros(6)).copy(),
                      sim.model.n_thrusters)
        t0 = time.perf_counter()
        call(sensor, truth)
        times.append(time.perf_counter() - t0)
    return times


def _throughput(sim: Simulation, n: int, every: int, out: Path) -> tuple[float, float, float]:
    """(seconds per frame of whole samples, files written by the run folder's image observer (they are
    encoded on its writer threads while the next frame renders: the time until the last file is
    written, per frame, median of 3 blocks); processor seconds per frame, every thread of the process
    counted, the physics steps between frames left out; median seconds of one frame's files on a
    writer thread)."""
    from bulletrov.recording.images import ImageFiles

    sensor = sim.sensors[0]
    blocks, cpus, encodes = [], [], []
    for b in range(3):
        files = ImageFiles(out / f"block{b}")
        files.on_start(sim)  # (its sonar subscription on the bus)
        for f in files._cameras.values():
            name = "_encode" if hasattr(f, "_encode") else "_write"  # (the code before its writer had two stages)
            setattr(f, name, _timed(getattr(f, name), encodes))
        total, steps, cpu0 = 0.0, 0.0, time.process_time()
        for _ in range(max(1, n // 3)):
            s0 = time.thread_time()
            sim.step(every)
            truth = Truth(sim.t, sim.engine.sample(np.zeros(sim.model.n_thrusters), np.zeros(6)).copy(),
                          sim.model.n_thrusters)
            steps += time.thread_time() - s0
            t0 = time.perf_counter()
            sensor.sample(truth)
            frame, ping = sensor.take_frame(), sensor.take_message()
            if frame is not None:
                files.on_frame(sim, sensor, frame)
            if ping is not None:
                sim.bus.publish(f"sensors/{sensor.name}", ping, ping[0])
            total += time.perf_counter() - t0
        t0 = time.perf_counter()
        files.on_end(sim, None)  # type: ignore[arg-type]  # the files still being written count
        blocks.append((total + time.perf_counter() - t0) / max(1, n // 3))
        cpus.append((time.process_time() - cpu0 - steps) / max(1, n // 3))
    return statistics.median(blocks), statistics.median(cpus), statistics.median(encodes) if encodes else 0.0


def _timed(func, into: list[float]):  # type: ignore[no-untyped-def]
    """``func``, its thread's processor time per call appended to ``into``."""
    def timed(*args):  # type: ignore[no-untyped-def]
        t0 = time.thread_time()
        try:
            return func(*args)
        finally:
            into.append(time.thread_time() - t0)
    return timed


def camera(renderer: str, width: int, height: int, frames: int, out: Path) -> dict[str, float]:
    """Medians [s]: render, end to end (per frame), cpu (per frame, every thread), png (one frame's
    files on a writer thread) and, for GL, the render's phases."""
    cam = {"type": "camera", "name": "front", "mount": "camera", "rate": 1, "width": width, "height": height,
           "water": "ocean", "renderer": renderer}
    with Simulation(_scenario(cam), engine="bullet") as sim:
        sensor = sim.sensors[0]
        assert sensor.renderer == renderer, f"asked for {renderer}, got {sensor.renderer}"
        _frames(sim, 3, 1, lambda s, t: s.render(t))
        gl = sensor._gl
        if gl is not None:
            gl.timings = {}
        render = _frames(sim, frames, 5, lambda s, t: s.render(t))
        res = {"render": statistics.median(render)}
        if gl is not None and gl.timings:
            res.update({k: statistics.median(v) for k, v in gl.timings.items()})
            res["pose + exposure"] = res["render"] - sum(res[k] for k in gl.timings)
            gl.timings = None
        res["whole"], res["cpu"], res["png"] = _throughput(sim, frames, 5, out / f"{renderer}_{width}")
        return res


def sonar(frames: int, out: Path) -> tuple[float, float, str]:
    son = {"type": "sonar", "name": "fls", "mount": {"position": [0.78, 0, 0.2], "euler_deg": [0, -10, 0]},
           "rate": 1, "preset": "oculus_m750d"}
    with Simulation(_scenario(son), engine="bullet") as sim:
        sensor = sim.sensors[0]
        _frames(sim, 2, 1, lambda s, t: s.ping(t))
        ping = _frames(sim, frames, 5, lambda s, t: s.ping(t))
        whole = _throughput(sim, frames, 5, out / "sonar")[0]
        return statistics.median(ping), whole, sensor.renderer


PHASES = ("setup", "draw", "raster", "readback", "pose + exposure")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=50)
    ap.add_argument("--renderers", nargs="+", default=["gl", "tiny"], choices=["gl", "tiny"])
    ap.add_argument("--sizes", nargs="+", default=["320x240", "640x480"], help="WxH")
    ap.add_argument("--no-sonar", action="store_true")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        out = Path(d)
        print(f"camera over the default seabed, medians of {args.frames} frames (ms, frames/s)")
        for size in args.sizes:
            w, h = (int(v) for v in size.split("x"))
            res = {r: camera(r, w, h, args.frames, out) for r in args.renderers}
            for r, f in res.items():
                print(f"  {w}x{h} {r:4s}: render {f['render'] * 1e3:6.2f} ms ({1 / f['render']:6.1f}/s), "
                      f"end to end with PNG {f['whole'] * 1e3:6.2f} ms ({1 / f['whole']:6.1f}/s); processor time "
                      f"per frame, every thread {f['cpu'] * 1e3:.2f} ms, its PNG on a writer thread "
                      f"{f['png'] * 1e3:.2f} ms")
                if r == "gl" and "setup" in f:
                    print("        render phases (ms): " + ", ".join(f"{k} {f[k] * 1e3:.2f}" for k in PHASES))
            if len(res) == 2:
                print(f"  {w}x{h} GL / TinyRenderer: {res['tiny']['render'] / res['gl']['render']:.1f}x render, "
                      f"{res['tiny']['whole'] / res['gl']['whole']:.1f}x end to end")
        if not args.no_sonar:
            ping, whole, renderer = sonar(max(10, args.frames // 2), out)
            print(f"sonar 512 beams x 512 bins, 1-40 m ({renderer}): ping {ping * 1e3:.2f} ms ({1 / ping:.1f} Hz), "
                  f"with PNG and .npy {whole * 1e3:.2f} ms ({1 / whole:.1f} Hz)")


if __name__ == "__main__":
    main()
