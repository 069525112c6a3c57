"""``bulletrov bench``: speed of the Bullet engine, the reference engine and a bare PyBullet loop.

All three run in the same process, interleaved, ``repeats`` times each; medians are printed. The
Bullet and reference figures are whole :meth:`Simulation.run` loops (ThrustForces, FluidForces, the
ENU->NED state modifier and the in-memory log); the bare loop makes the same PyBullet calls per step
(two state reads, one force, one torque, one step) and nothing else. Writing timeseries.csv is timed
separately (streamed while a command runs).
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
from bulletrov._pybullet import pb

from bulletrov.config import load_scenario, load_scenario_dict
from bulletrov.observer import Observer, Rows
from bulletrov.simulation import Simulation
from bulletrov.urdf import urdf_text

DT = 0.01


#: whole-loop runs, 100 s simulated each: label -> shipped scenario
CONTROL_RUNS = {
    "lawn mower, 6 control modules at 10 Hz": "lawnmower_current_los_b",
    "+ EKF on USBL, DVL, depth, heading, IMU (loop on the estimate)": "lawnmower_ekf",
}


def _scenario(steps: int):  # type: ignore[no-untyped-def]
    return load_scenario_dict({"simulation": {"dt": DT, "duration": steps * DT},
                               "inputs": {"rpm": [0, 0, 0, 700, 1000]}})


def bare_pybullet_loop(steps: int) -> float:
    """Seconds for ``steps`` iterations of the bare PyBullet loop on the Minerva body."""
    sim = Simulation(_scenario(1), engine="reference")  # only to build the vehicle model
    model = sim.model
    sim.close()
    c = pb.connect(pb.DIRECT)
    try:
        pb.setGravity(0, 0, 0, physicsClientId=c)
        pb.setPhysicsEngineParameter(fixedTimeStep=DT, numSubSteps=0, physicsClientId=c)
        fd, path = tempfile.mkstemp(suffix=".urdf")
        with os.fdopen(fd, "w") as f:
            f.write(urdf_text(model))
        body = pb.loadURDF(path, basePosition=(0, 0, -5), flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=c)
        os.unlink(path)
        pb.changeDynamics(body, -1, linearDamping=0, angularDamping=0, physicsClientId=c)
        force, torque, frame = (1.0, 0.0, 0.0), (0.0, 0.0, 0.1), pb.WORLD_FRAME
        t0 = time.perf_counter()
        for _ in range(steps):
            pos, orn = pb.getBasePositionAndOrientation(body, physicsClientId=c)
            v, w = pb.getBaseVelocity(body, physicsClientId=c)
            pb.applyExternalForce(body, -1, force, pos, frame, physicsClientId=c)
            pb.applyExternalTorque(body, -1, torque, frame, physicsClientId=c)
            pb.stepSimulation(physicsClientId=c)
        return time.perf_counter() - t0
    finally:
        pb.disconnect(c)


class WallClock(Observer):
    """The wall clock after every block of steps (``ticks``: (step, seconds since the start))."""

    def on_start(self, sim: Simulation) -> None:
        self.ticks: list[tuple[int, float]] = []
        self._t0 = time.perf_counter()

    def on_rows(self, sim: Simulation, rows: Rows) -> None:
        self.ticks.append((rows.k0 + len(rows), time.perf_counter() - self._t0))


def engine_loop(engine: str, steps: int, clock: WallClock | None = None):  # type: ignore[no-untyped-def]
    with Simulation(_scenario(steps), engine=engine, observers=[clock] if clock else []) as sim:
        return sim.run()


def run_benchmark(steps: int = 20000, repeats: int = 5, long_run: bool = False) -> dict[str, float]:
    """Print and return the figures (median microseconds per physics step and ratios)."""
    # warm up: compile or load the kernels, first PyBullet connection
    engine_loop("bullet", 200)
    engine_loop("reference", 200)
    bare_pybullet_loop(200)
    times: dict[str, list[float]] = {"bare": [], "bullet": [], "reference": []}
    for _ in range(repeats):
        times["bare"].append(bare_pybullet_loop(steps) / steps)
        times["bullet"].append(engine_loop("bullet", steps).wall_time / steps)
        times["reference"].append(engine_loop("reference", steps).wall_time / steps)
    med = {k: statistics.median(v) for k, v in times.items()}
    print(f"bulletrov bench: {steps} steps x {repeats} runs each, dt = {DT} s, medians (same process)")
    print(f"{'loop':<34}{'us/step':>9}{'steps/s':>11}{'x real time':>13}{'vs bare':>9}")
    labels = {"bare": "bare PyBullet loop", "bullet": "Bullet engine (full step + log)",
              "reference": "reference engine (Euler)"}
    for k in ("bare", "bullet", "reference"):
        us = med[k] * 1e6
        print(f"{labels[k]:<34}{us:>9.2f}{1 / med[k]:>11.0f}{DT / med[k]:>13.0f}{med[k] / med['bare']:>9.2f}")
    # CSV writing (once per run, after the loop)
    r = engine_loop("bullet", steps)
    from bulletrov.recording.timeseries import write_timeseries

    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        write_timeseries(r, Path(d) / "timeseries.csv")
        csv_us = (time.perf_counter() - t0) / r.data.shape[0] * 1e6
    print(f"writing timeseries.csv: {csv_us:.2f} us per row (after the loop)")
    out = {"bare_us": med["bare"] * 1e6, "bullet_us": med["bullet"] * 1e6, "reference_us": med["reference"] * 1e6,
           "bullet_vs_bare": med["bullet"] / med["bare"], "csv_us_per_row": csv_us}
    # a world with a seabed: contact checks every step
    world_times = []
    for _ in range(repeats):
        sc = load_scenario_dict({"world": "flat_seabed", "simulation": {"dt": DT, "duration": steps * DT},
                                 "inputs": {"rpm": [0, 0, 0, 700, 1000]}})
        with Simulation(sc, engine="bullet") as sim:
            world_times.append(sim.run().wall_time / steps)
    w_us = statistics.median(world_times) * 1e6
    print(f"Bullet engine over flat_seabed (contact checks): {w_us:.2f} us/step ({DT / (w_us * 1e-6):.0f}x real time)")
    out["bullet_seabed_us"] = w_us
    for label, name in CONTROL_RUNS.items():
        walls = []
        for _ in range(repeats):
            with Simulation(load_scenario(name, ["simulation.duration=100"])) as sim:
                walls.append(sim.run().wall_time)
        wall = statistics.median(walls)
        print(f"{label}: {wall / 1e4 * 1e6:.2f} us/step ({100.0 / wall:.0f}x real time)")
        out[f"control_x_real_time_{len(out)}"] = 100.0 / wall
    cam = camera_fps()
    print(f"camera 320x240 over the default seabed: render {cam['render_fps']:.1f} frames/s, render + underwater "
          f"effect {cam['effect_fps']:.1f} frames/s, with PNG writing {cam['png_fps']:.1f} frames/s")
    out.update(cam)
    if long_run:
        n = int(3600 / DT)
        ratios, firsts, lasts, walls = [], [], [], []
        for _ in range(3):
            clock = WallClock()
            r = engine_loop("bullet", n, clock)
            steps_at, wall_at = np.array(clock.ticks).T
            per_chunk = np.diff(np.concatenate([[0.0], wall_at])) / np.diff(np.concatenate([[0], steps_at]))
            tenth = max(1, len(per_chunk) // 10)
            first, last = float(np.median(per_chunk[:tenth])), float(np.median(per_chunk[-tenth:]))
            ratios.append(last / first)
            firsts.append(first)
            lasts.append(last)
            walls.append(r.wall_time)
        print(f"one hour simulated ({n} steps), 3 runs: {statistics.median(walls):.1f} s each "
              f"({3600 / statistics.median(walls):.0f}x real time); last 10% / first 10% of the steps: "
              f"{statistics.median(lasts) * 1e6:.2f} / {statistics.median(firsts) * 1e6:.2f} us/step, ratio "
              f"{statistics.median(ratios):.3f} (runs: {', '.join(f'{x:.3f}' for x in ratios)})")
        out.update(long_ratio=statistics.median(ratios))
    return out


def camera_fps(frames: int = 40) -> dict[str, float]:
    """Frames per second of the camera over the default seabed (median of single-frame timings)."""
    import cv2

    from bulletrov.sensors.base import Truth

    sc = load_scenario_dict({"world": "seabed", "initial": {"position_ned": [-43, -14, 20.5], "euler_deg": [0, 0, 60]},
                             "simulation": {"duration": 1},
                             "sensors": [{"type": "camera", "mount": "camera", "width": 320, "height": 240}]})
    with Simulation(sc, engine="bullet") as sim:
        cam = sim.sensors[0]
        truth = Truth(0.0, sim.engine.sample(np.zeros(5), np.zeros(6)).copy(), 5)
        cam.render(truth)
        p, r_cam = cam.camera_pose(truth)
        from bulletrov.frames import ned_to_enu

        view = pb.computeViewMatrix(ned_to_enu(p).tolist(), ned_to_enu(p + r_cam[:, 0]).tolist(),
                                    ned_to_enu(-r_cam[:, 2]).tolist(), physicsClientId=cam.client)
        render, effect, png = [], [], []
        with tempfile.TemporaryDirectory() as d:
            for _ in range(frames):
                t0 = time.perf_counter()
                pb.getCameraImage(320, 240, view, cam.projection, renderer=pb.ER_TINY_RENDERER, shadow=0,
                                  flags=pb.ER_NO_SEGMENTATION_MASK, physicsClientId=cam.client)
                t1 = time.perf_counter()
                rgb, _ = cam.render(truth)
                t2 = time.perf_counter()
                cv2.imwrite(str(Path(d) / "f.png"), rgb[..., ::-1])
                t3 = time.perf_counter()
                render.append(t1 - t0)
                effect.append(t2 - t1)
                png.append(t2 - t1 + t3 - t2)
    return {"render_fps": 1 / statistics.median(render), "effect_fps": 1 / statistics.median(effect),
            "png_fps": 1 / statistics.median(png)}
