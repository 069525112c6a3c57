"""The runs of a sweep that the batched engine can take, run as one batch (``bulletrov batch --engine batched``).

A run qualifies when its scenario (with its overrides) is one vehicle in open loop: no control
modules, no extra actuators, a constant current, the Euler integrator; its inputs may follow a
schedule. Runs of the same vehicle structure (thrusters, their model and dynamics, dt) are stepped
together by :class:`~bulletrov.engines.batched.BatchedEngine`, each with its own vehicle file's
parameters, initial state, current, duration and input schedule; the others go the per-run way.

A row is the row of the per-run path (:data:`bulletrov.batch.task.ROW_COLUMNS`): the same status and
final pose (the reference engine's physics bit for bit, so the same digits when the scenario runs the
reference engine; a Bullet scenario's per-run rows differ by Bullet's own integration), no control
figures (open loop has none); ``real_time_factor`` is the batch's: simulated seconds of the run over
its share of the batch's wall time.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from bulletrov.batch.design import PlannedRun
from bulletrov.batch.task import FIGURES, TaskResult
from bulletrov.config import Scenario, build_vehicle_model
from bulletrov.config.loading import load_scenario_dict
from bulletrov.current import CurrentModel
from bulletrov.engines.batched import BatchedEngine
from bulletrov.frames import euler_from_quats
from bulletrov.hydro import pack_hydro
from bulletrov.inputs import InputSchedule
from bulletrov.state import make_state
from bulletrov.thrusters import pack_thrusters

#: most runs stepped in one batch (memory: about 3 kB of parameters and state a run)
MAX_BATCH = 65_536


def why_not(sc: Scenario) -> str:
    """Why the batched engine cannot take this scenario's run ('' if it can)."""
    cfg = sc.config
    if cfg.vehicles is not None:
        return "several vehicles"
    if cfg.control is not None and cfg.control.modules:
        return "control modules"
    if cfg.actuators:
        return "extra actuators"
    if CurrentModel.from_config(cfg.environment, 0).varies:
        return "a varying current"
    if cfg.simulation.integrator != "euler":
        return f"the {cfg.simulation.integrator} integrator"
    return ""


class _Run:
    def __init__(self, planned: PlannedRun, sc: Scenario) -> None:
        cfg = sc.config
        self.planned = planned
        self.model = build_vehicle_model(sc.vehicle, cfg.environment)
        self.dt = float(cfg.simulation.dt)
        self.steps = int(round(cfg.simulation.duration / self.dt))
        self.duration = float(cfg.simulation.duration)
        ini = cfg.initial
        self.x0 = make_state(np.array(ini.position_ned), np.radians(ini.euler_deg), np.array(ini.velocity_body))
        self.current = np.array(cfg.environment.current_ned, dtype=float)
        self.segments = InputSchedule(cfg.inputs, self.model.n_thrusters, self.dt).segments
        eng = BatchedEngine(self.model, 1, self.dt)  # its thruster dynamics' parameters
        self.lag = eng.lag[0]
        self.key = (self.model.n_thrusters, self.model.thrusters.model, eng.motor_size, len(eng.lag[0]),
                    len(eng.thr[0]), self.dt)


def split(raw: dict[str, Any], file: Path, overrides: list[str],
          runs: list[PlannedRun]) -> tuple[list[tuple[PlannedRun, Any]], list[PlannedRun]]:
    """(the runs the batched engine takes, with their loaded scenario, or the ConfigError that failed
    them; the others)."""
    take: list[tuple[PlannedRun, Any]] = []
    rest: list[PlannedRun] = []
    for r in runs:
        try:
            sc = load_scenario_dict(raw, file, [*overrides, *r.overrides])
        except Exception as e:  # the per-run path reports it in the run's row
            take.append((r, e))
            continue
        (rest.append(r) if why_not(sc) else take.append((r, sc)))
    return take, rest


def run_batched(taken: list[tuple[PlannedRun, Any]]) -> Iterator[tuple[PlannedRun, TaskResult]]:
    """The rows of the runs :func:`split` took, batch by batch (a failed load is its row's error)."""
    groups: dict[tuple[Any, ...], list[_Run]] = {}
    for r, sc in taken:
        if isinstance(sc, Exception):
            yield r, TaskResult({"status": "error", "error": f"{type(sc).__name__}: {sc}"})
            continue
        run = _Run(r, sc)
        groups.setdefault(run.key, []).append(run)
    for group in groups.values():
        for lo in range(0, len(group), MAX_BATCH):
            yield from _run_group(group[lo:lo + MAX_BATCH])


def _run_group(runs: list[_Run]) -> Iterator[tuple[PlannedRun, TaskResult]]:
    from bulletrov._jit import compile_ahead

    n = len(runs)
    eng = BatchedEngine(runs[0].model, n, runs[0].dt)
    compile_ahead()  # (the kernel's compilation is not the runs' time)
    t0 = time.perf_counter()
    for i, run in enumerate(runs):
        eng.hydro[i] = pack_hydro(run.model.hydro)
        eng.thr[i] = pack_thrusters(run.model.thrusters)
        eng.lag[i] = run.lag
        eng.current[i] = run.current
    eng.set_dirty()
    rho = {float(r.model.water_density) for r in runs}
    eng.x[:] = 0.0
    for i, run in enumerate(runs):
        eng.reset(run.x0, np.arange(n) == i)
    nt = eng.n_thrusters
    cmd = np.zeros((n, nt))
    wrench = np.zeros((n, 6))
    steps = np.array([r.steps for r in runs])
    # every step where some run's input changes or a run ends
    bounds = sorted({0, *steps.tolist(), *(s for r in runs for s, _, _ in r.segments if s < r.steps)})
    next_seg = [0] * n
    for b0, b1 in zip(bounds[:-1], bounds[1:]):
        for i, run in enumerate(runs):
            segs = run.segments
            while next_seg[i] < len(segs) and segs[next_seg[i]][0] <= b0:
                _, rpm, w = segs[next_seg[i]]
                cmd[i], wrench[i] = rpm, w
                next_seg[i] += 1
        active = steps > b0
        if not active.any():
            break
        for density in rho:  # (one water density in practice)
            eng.rho = density
            mask = active & np.array([float(r.model.water_density) == density for r in runs])
            eng.advance(cmd, wrench, b1 - b0, mask)
    wall = (time.perf_counter() - t0) / n
    eul = euler_from_quats(np.ascontiguousarray(eng.x[:, 3:7]))
    for i, run in enumerate(runs):
        x = eng.x[i]
        ok = bool(np.isfinite(x).all())
        row: dict[str, Any] = {"status": "ok" if ok else "error",
                               "error": "" if ok else "the state became non-finite",
                               "real_time_factor": run.duration / wall if wall > 0 else None}
        for f in FIGURES:
            row[f] = None
        row.update(final_north=float(x[0]), final_east=float(x[1]), final_down=float(x[2]),
                   final_yaw_deg=math.degrees(float(eul[i, 2])))
        yield run.planned, TaskResult(row)
