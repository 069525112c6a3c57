"""Batch runs: one scenario over a grid of overrides and seeds, in parallel, summarised in one table.

Each combination of the ``--vary`` values (a cartesian product) and the seeds is a run; every run is
validated before the first starts. ``DIR/batch.csv`` holds one row per run: the varied values, the
seed, the status, the real-time factor, the path-following figures of ``summary.json`` (with a
planner) and the final pose; ``DIR/batch.json`` adds median, min and max per figure. With
``keep_runs`` each run also writes its own folder ``DIR/run_NNN/``.
"""

from __future__ import annotations

import concurrent.futures
import itertools
import json
import math
import multiprocessing
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from bulletrov.config import load_scenario
from bulletrov.errors import ConfigError, excerpt
from bulletrov.recording.outputs import write_table
from bulletrov.yamlio import loads

#: figures of a run's control summary copied into the table
FIGURES = ("rms_distance_to_path", "max_distance_to_path", "mean_abs_cross_track", "rms_depth_error",
           "rms_heading_error_deg", "closest_to_last_waypoint", "time_at_closest")

#: most seeds one ``--seeds A-B`` may ask for
MAX_SEEDS = 100_000


def parse_vary(text: str) -> tuple[str, list[Any]]:
    """``KEY=[v1, v2, ...]`` (a YAML list) -> (key, values)."""
    if "=" not in text:
        raise ConfigError(f"--vary expects KEY=[v1, v2, ...], got {excerpt(text)}", "command line", "--vary")
    key, value = text.split("=", 1)
    values = loads(value, "command line", f"--vary {key.strip()}")
    if not isinstance(values, list) or not values:
        raise ConfigError("expected a non-empty YAML list of values", "command line", f"--vary {key}")
    return key.strip(), values


def parse_seeds(text: str | None) -> list[int | None]:
    """``0-9`` or ``1,5,7`` -> seeds; None keeps the scenario's seed."""
    if text is None:
        return [None]
    try:
        if "-" in text:
            a, b = (int(x) for x in text.split("-", 1))
            if b - a >= MAX_SEEDS:
                raise ConfigError(f"{b - a + 1} seeds: more than {MAX_SEEDS} runs", "command line", "--seeds")
            seeds = list(range(a, b + 1))
        else:
            seeds = [int(x) for x in text.split(",")]
    except ValueError:
        seeds = []
    if not seeds or min(seeds) < 0:
        raise ConfigError(f"expected A-B (A <= B) or a comma-separated list of integers >= 0, got {excerpt(text)}",
                          "command line", "--seeds")
    return list(seeds)


def _dump(value: Any) -> str:
    return yaml.safe_dump(value, default_flow_style=True, width=10**6).strip().removesuffix("...").strip()


def plan(varies: list[tuple[str, list[Any]]], seeds: list[int | None]) -> list[dict[str, Any]]:
    """The runs: {"values": {key: value}, "seed": seed or None, "overrides": [KEY=VALUE, ...]}."""
    runs = []
    keys = [k for k, _ in varies]
    for combo in itertools.product(*[v for _, v in varies]):
        for seed in seeds:
            overrides = [f"{k}={_dump(v)}" for k, v in zip(keys, combo)]
            if seed is not None:
                overrides.append(f"simulation.seed={seed}")
            runs.append({"values": dict(zip(keys, combo)), "seed": seed, "overrides": overrides})
    return runs


def _run_one(scenario: str, overrides: list[str], run_dir: str | None) -> dict[str, Any]:
    """One run in a worker process: its row of figures (never raises for a failed run)."""
    from bulletrov.recording.outputs import RunFolder
    from bulletrov.simulation import Simulation

    sc = load_scenario(scenario, overrides)
    out = Path(run_dir) if run_dir else None
    folder = RunFolder(out, sc, plots=False)  # out None: the summary only
    with Simulation(sc, output_dir=out, observers=[folder], keep=False) as sim:
        result = sim.run()
    summary = folder.summary or {}
    row: dict[str, Any] = {"status": "error" if result.error else "ok", "error": result.error or "",
                           "real_time_factor": result.real_time_factor}
    control = summary.get("control") or {}
    for f in FIGURES:
        row[f] = control.get(f)
    final = summary.get("final_state")
    if final:
        row.update(final_north=final["north"], final_east=final["east"], final_down=final["down"],
                   final_yaw_deg=math.degrees(final["yaw"]))
    return row


def run_batch(scenario: str, overrides: list[str], varies: list[tuple[str, list[Any]]], seeds: list[int | None],
              out: Path, jobs: int = 2, keep_runs: bool = False, progress: bool = True,
              overwrite: bool = False) -> list[dict[str, Any]]:
    """Validate every run, execute them on ``jobs`` processes, write batch.csv / batch.json; the rows."""
    runs = plan(varies, seeds)
    for r in runs:  # every combination must load before anything runs or is written
        load_scenario(scenario, [*overrides, *r["overrides"]])
    from bulletrov.recording import folder as run_folder

    run_folder.prepare(out, overwrite=overwrite)  # checked, emptied and locked before any run
    rows: list[dict[str, Any] | None] = [None] * len(runs)
    ctx = multiprocessing.get_context("fork")
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(runs), unit="run", leave=False)
    with concurrent.futures.ProcessPoolExecutor(max_workers=max(1, jobs), mp_context=ctx) as pool:
        futures = {pool.submit(_run_one, scenario, [*overrides, *r["overrides"]],
                               str(out / f"run_{i:03d}") if keep_runs else None): i for i, r in enumerate(runs)}
        for fut in concurrent.futures.as_completed(futures):
            i = futures[fut]
            try:
                row = fut.result()
            except Exception as e:  # a worker died: that run failed, the others go on
                row = {"status": "error", "error": f"{type(e).__name__}: {e}"}
            rows[i] = {"run": i, **{k: _dump(v) for k, v in runs[i]["values"].items()},
                       "seed": runs[i]["seed"], **row}
            if bar is not None:
                bar.update(1)
    if bar is not None:
        bar.close()
    done = [r for r in rows if r is not None]
    write_table(out / "batch.csv", done, digits=6)
    (out / "batch.json").write_text(json.dumps({"scenario": scenario, "overrides": overrides,
                                                "vary": {k: v for k, v in varies}, "runs": len(done),
                                                "failed": sum(r["status"] != "ok" for r in done),
                                                "figures": statistics(done)}, indent=2) + "\n")
    run_folder.release(out)
    return done


def statistics(rows: list[dict[str, Any]]) -> dict[str, dict[str, float]]:
    """Median, min and max of each numeric figure over the runs that have it."""
    out = {}
    for key in (*FIGURES, "real_time_factor"):
        vals = [r[key] for r in rows if isinstance(r.get(key), (int, float)) and math.isfinite(r[key])]
        if vals:
            out[key] = {"median": float(np.median(vals)), "min": float(min(vals)), "max": float(max(vals))}
    return out
