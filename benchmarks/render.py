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

For GL it also prints the processor time of one frame per thread, which a loaded machine disturbs
less than the wall clock: the loop thread's (the whole render call: pose, set-up, draw calls, waiting
excluded, readback, exposure), llvmpipe's threads' (rasterising and shading, from Linux's
``/proc/self/task/*/schedstat``) and a writer thread's PNG, their sum and the frames/s that sum
allows at best on this machine's cores (every core busy all the time, nothing else running). With
``--raster-parts`` it splits llvmpipe's time by drawing the same frames, interleaved in this process,
with reduced camera shaders (not the product's images, a measurement only): without the texture,
without the water model (surface colour and range only), and with a flat colour and the range (what
rasterising the triangles costs without shading).

    python benchmarks/render.py [--frames 50] [--renderers gl tiny] [--sizes 320x240 640x480] [--no-sonar]
                                [--raster-parts]
"""

from __future__ import annotations

import argparse
import os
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


def thread_cpu(prefix: str) -> float | None:
    """Processor seconds so far of this process's threads whose name starts with ``prefix`` (from
    Linux's ``/proc/self/task/*/schedstat``), None where there is no such file."""
    total, found = 0, False
    try:
        tasks = os.listdir("/proc/self/task")
    except OSError:
        return None
    for tid in tasks:
        try:
            with open(f"/proc/self/task/{tid}/comm") as f:
                if not f.read().startswith(prefix):
                    continue
            with open(f"/proc/self/task/{tid}/schedstat") as f:
                total += int(f.read().split()[0])  # nanoseconds on a processor
            found = True
        except (OSError, ValueError, IndexError):
            continue
    return total * 1e-9 if found else None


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


def _render_cpu(sim: Simulation, n: int, every: int) -> tuple[float, float | None]:
    """Processor seconds per frame of ``CameraSensor.render``: the loop thread's (median) and
    llvmpipe's threads' (mean; None without schedstat)."""
    sensor = sim.sensors[0]
    loop: list[float] = []
    lp0 = thread_cpu("llvmpipe")

    def call(s, t):  # type: ignore[no-untyped-def]
        c0 = time.thread_time()
        s.render(t)
        loop.append(time.thread_time() - c0)

    _frames(sim, n, every, call)
    lp1 = thread_cpu("llvmpipe")
    return statistics.median(loop), (lp1 - lp0) / n if lp0 is not None and lp1 is not None else None


def camera(renderer: str, width: int, height: int, frames: int, out: Path) -> dict[str, float]:
    """Medians [s]: render, end to end (per frame), cpu (per frame, every thread), png (one frame's
    files on a writer thread) and, for GL, the render's phases and the processor time per frame of
    the loop thread (``loop cpu``) and of llvmpipe's threads (``raster cpu``)."""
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
            loop, raster = _render_cpu(sim, frames, 5)
            res["loop cpu"] = loop
            if raster is not None:
                res["raster cpu"] = raster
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

#: --raster-parts: the camera shader's last lines replaced (a measurement, not the product's images);
#: every uniform and input stays in use (times 1e-30), so that the renderer's set-up is unchanged
_SHADE = "out_radiance = vec4(J * irr * trans + b_inf * (vec3(1.0) - trans) + back, r);"
_KEEP = ("1e-30 * (c + kd + b_inf + b + sun + lamp_power + lamp_range + light_dir + ambient + diffuse"
         " + v_normal + vec3(v_uv, v_color.a))")
RASTER_PARTS = {
    "as shipped": {},
    "no texture": {"if (v_color.a > 0.5) albedo *= texture(tex, v_uv).rgb;":
                   "albedo += 1e-30 * vec3(textureSize(tex, 0), v_uv.x + v_color.a);"},
    "no water model": {_SHADE: f"out_radiance = vec4(J + {_KEEP}, r);"},
    "flat colour": {_SHADE: f"out_radiance = vec4(v_color.rgb + 1e-30 * J + {_KEEP}, r);",
                    "if (v_color.a > 0.5) albedo *= texture(tex, v_uv).rgb;":
                    "albedo += 1e-30 * vec3(textureSize(tex, 0), v_uv.x);"},
}


def raster_parts(width: int, height: int, frames: int) -> dict[str, float] | None:
    """llvmpipe's processor seconds per frame (median) of the camera pass for each shader of
    :data:`RASTER_PARTS`, the same frames drawn by each in turn (order alternating); None without
    schedstat."""
    from bulletrov.frames import ned_to_enu
    from bulletrov._pybullet import pb
    from bulletrov.render.gl import GLRenderer
    from bulletrov.render.scene import scene_of_world
    from bulletrov.sensors.underwater import shading_terms

    if not os.path.isdir("/proc/self/task"):
        return None
    cam = {"type": "camera", "name": "front", "mount": "camera", "rate": 1, "width": width, "height": height,
           "water": "ocean", "renderer": "gl"}
    with Simulation(_scenario(cam), engine="bullet") as sim:
        sensor = sim.sensors[0]
        renderers = {}
        for name, edits in RASTER_PARTS.items():
            source = GLRenderer.camera_fragment
            for old, new in edits.items():
                assert old in source, f"--raster-parts: the camera shader has no {old!r}"
                source = source.replace(old, new)
            cls = type("Variant", (GLRenderer,), {"camera_fragment": source})
            renderers[name] = cls(scene_of_world(sensor.ctx.render), width, height, hide_body=sensor.hidden_body)
        spent: dict[str, list[float]] = {name: [] for name in renderers}
        try:
            for i in range(frames):
                sim.step(5)
                truth = Truth(sim.t, sim.engine.sample(np.zeros(sim.model.n_thrusters), np.zeros(6)).copy(),
                              sim.model.n_thrusters)
                p, r_cam = sensor.camera_pose(truth)
                eye = ned_to_enu(p)
                view = pb.computeViewMatrix(eye.tolist(), ned_to_enu(p + r_cam[:, 0]).tolist(),
                                            ned_to_enu(-r_cam[:, 2]).tolist(), physicsClientId=sensor.client)
                terms = shading_terms(sensor.water, float(p[2]), sensor.cfg.lamps.power, sensor.cfg.lamps.range)
                names = list(renderers) if i % 2 else list(renderers)[::-1]
                for name in names:
                    c0 = thread_cpu("llvmpipe")
                    renderers[name].camera(view, sensor.projection, eye, terms)
                    spent[name].append(thread_cpu("llvmpipe") - c0)  # type: ignore[operator]
        finally:
            for r in renderers.values():
                r.release()
        return {name: statistics.median(v[2:]) for name, v in spent.items()}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=50)
    ap.add_argument("--renderers", nargs="+", default=["gl", "tiny"], choices=["gl", "tiny"])
    ap.add_argument("--sizes", nargs="+", default=["320x240", "640x480"], help="WxH")
    ap.add_argument("--no-sonar", action="store_true")
    ap.add_argument("--raster-parts", action="store_true",
                    help="split llvmpipe's processor time by drawing with reduced camera shaders")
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
                if r == "gl" and "raster cpu" in f:
                    total = f["loop cpu"] + f["raster cpu"] + f["png"]
                    cores = os.cpu_count() or 1
                    print(f"        processor time per frame (ms): loop thread {f['loop cpu'] * 1e3:.2f}, "
                          f"llvmpipe's threads {f['raster cpu'] * 1e3:.2f}, PNG on a writer thread "
                          f"{f['png'] * 1e3:.2f}: {total * 1e3:.2f} in all, so at best {cores / total:.0f} "
                          f"frames/s on {cores} cores")
            if args.raster_parts and "gl" in args.renderers:
                parts = raster_parts(w, h, args.frames)
                if parts:
                    print(f"  {w}x{h} llvmpipe's processor time per frame by camera shader (ms, same frames, "
                          f"interleaved): " + ", ".join(f"{k} {v * 1e3:.2f}" for k, v in parts.items()))
            if len(res) == 2:
                print(f"  {w}x{h} GL / TinyRenderer: {res['tiny']['render'] / res['gl']['render']:.1f}x render, "
                      f"{res['tiny']['whole'] / res['gl']['whole']:.1f}x end to end")
        if not args.no_sonar:
            ping, whole, renderer = sonar(max(10, args.frames // 2), out)
            print(f"sonar 512 beams x 512 bins, 1-40 m ({renderer}): ping {ping * 1e3:.2f} ms ({1 / ping:.1f} Hz), "
                  f"with PNG and .npy {whole * 1e3:.2f} ms ({1 / whole:.1f} Hz)")


if __name__ == "__main__":
    main()
