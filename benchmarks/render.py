"""Camera and sonar frames per second, GL rasteriser against TinyRenderer, in this process.

The camera of ``scenarios/seabed_camera.yaml`` (its mount, the default seabed with rocks and the
pipeline, ocean water, lamps, auto exposure) flies its path; per renderer and image size it prints the
median over ``--frames`` frames of
- render: the frame with the underwater model and exposure (``CameraSensor.render``);
- end to end: the camera's whole sample, PNG written (``CameraSensor.sample`` with an output folder);
and the ratio GL / TinyRenderer. Then the sonar (Oculus M750d-like: 512 beams x 512 bins, 1-40 m)
over the same seabed: the ping alone, and with its PNG and .npy written. The physics steps between
frames are not timed.

    python benchmarks/render.py [--frames 50]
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


def _throughput(sim: Simulation, n: int, every: int, out: Path) -> float:
    """Seconds per frame of whole samples, files written by the run folder's image observer (they are
    encoded on its writer threads while the next frame renders: the time until the last file is
    written, per frame, median of 3 blocks)."""
    from bulletrov.recording.images import ImageFiles

    sensor = sim.sensors[0]
    blocks = []
    for b in range(3):
        files = ImageFiles(out / f"block{b}")
        files.on_start(sim)  # (its sonar subscription on the bus)
        total = 0.0
        for _ in range(max(1, n // 3)):
            sim.step(every)
            truth = Truth(sim.t, sim.engine.sample(np.zeros(sim.model.n_thrusters), np.zeros(6)).copy(),
                          sim.model.n_thrusters)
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
    return statistics.median(blocks)


def camera(renderer: str, width: int, height: int, frames: int, out: Path) -> tuple[float, float]:
    """(median render [s], end to end [s per frame])."""
    cam = {"type": "camera", "name": "front", "mount": "camera", "rate": 1, "width": width, "height": height,
           "water": "ocean", "renderer": renderer}
    with Simulation(_scenario(cam), engine="bullet") as sim:
        sensor = sim.sensors[0]
        assert sensor.renderer == renderer, f"asked for {renderer}, got {sensor.renderer}"
        render = _frames(sim, 3, 1, lambda s, t: s.render(t)) and _frames(sim, frames, 5, lambda s, t: s.render(t))
        whole = _throughput(sim, frames, 5, out / f"{renderer}_{width}")
        return statistics.median(render), whole


def sonar(frames: int, out: Path) -> tuple[float, float, str]:
    son = {"type": "sonar", "name": "fls", "mount": {"position": [0.78, 0, 0.2], "euler_deg": [0, -10, 0]},
           "rate": 1, "preset": "oculus_m750d"}
    with Simulation(_scenario(son), engine="bullet") as sim:
        sensor = sim.sensors[0]
        _frames(sim, 2, 1, lambda s, t: s.ping(t))
        ping = _frames(sim, frames, 5, lambda s, t: s.ping(t))
        whole = _throughput(sim, frames, 5, out / "sonar")
        return statistics.median(ping), whole, sensor.renderer


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=50)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        out = Path(d)
        print(f"camera over the default seabed, medians of {args.frames} frames (ms, frames/s)")
        for w, h in ((320, 240), (640, 480)):
            res = {r: camera(r, w, h, args.frames, out) for r in ("gl", "tiny")}
            for r in ("gl", "tiny"):
                render, whole = res[r]
                print(f"  {w}x{h} {r:4s}: render {render * 1e3:6.2f} ms ({1 / render:6.1f}/s), "
                      f"end to end with PNG {whole * 1e3:6.2f} ms ({1 / whole:6.1f}/s)")
            print(f"  {w}x{h} GL / TinyRenderer: {res['tiny'][0] / res['gl'][0]:.1f}x render, "
                  f"{res['tiny'][1] / res['gl'][1]:.1f}x end to end")
        ping, whole, renderer = sonar(max(10, args.frames // 2), out)
        print(f"sonar 512 beams x 512 bins, 1-40 m ({renderer}): ping {ping * 1e3:.2f} ms ({1 / ping:.1f} Hz), "
              f"with PNG and .npy {whole * 1e3:.2f} ms ({1 / whole:.1f} Hz)")


if __name__ == "__main__":
    main()
