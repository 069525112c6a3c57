"""``bulletrov batch --engine batched``: the open-loop runs of a sweep as one batch, the rows of the per-run path."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from bulletrov.batch.batched import run_batched, split
from bulletrov.batch.design import Design, iter_plan, parse_vary
from bulletrov.batch.table import _cell, read_rows
from bulletrov.batch.task import ROW_COLUMNS, RunSpec, run_task
from bulletrov.config.loading import read_yaml, scenario_path

SETS = ["engine=reference", "simulation.duration=2"]
VARY = ["inputs.rpm=[[0, 0, 0, 700, 1000], [0, 300, 300, 900, -800]]",
        "initial.velocity_body=[[0, 0, 0, 0, 0, 0], [0.2, 0, 0.1, 0, 0, 0.05]]",
        "environment.current_ned=[[0, 0, 0], [0.1, -0.05, 0]]"]


def test_batched_rows_are_the_per_run_rows_to_the_last_digit():
    """Eight open-loop runs of the demo (commands, initial velocities, currents varied) on the reference
    engine: every figure of every row as batch.csv writes it equals the per-run path's (run_task, what
    a Dask worker runs), but the real-time factor (a timing); a closed-loop scenario goes per run."""
    file = scenario_path("demo")
    raw = read_yaml(file, "scenario file")
    plan = list(iter_plan(Design(tuple(parse_vary(v) for v in VARY), (None,))))
    taken, rest = split(raw, file, SETS, plan)
    assert len(taken) == 8 and not rest
    rows = dict((r.key, res.row) for r, res in run_batched(taken))
    for r in plan:
        single = run_task(RunSpec(raw, str(file), (*SETS, *r.overrides))).row
        assert single["status"] == rows[r.key]["status"] == "ok"
        for c in ROW_COLUMNS:
            if c != "real_time_factor":
                assert _cell(rows[r.key].get(c)) == _cell(single.get(c)), (r.overrides, c)
    dp = scenario_path("dp_current")
    _, rest = split(read_yaml(dp, "scenario file"), dp, [], plan[:1])
    assert len(rest) == 1


def test_batch_command_with_engine_batched(tmp_path: Path):
    out = tmp_path / "sweep"
    cmd = [sys.executable, "-m", "bulletrov", "batch", "demo", *[f"--set={s}" for s in SETS], "--vary", VARY[0],
           "--seeds", "0-1", "--engine", "batched", "--out", str(out), "--no-plots", "--no-progress"]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    header, rows = read_rows(out / "batch.csv")
    assert len(rows) == 4 and all(r["status"] == "ok" for r in rows)
    assert [int(r["run"]) for r in rows] == [0, 1, 2, 3]
    assert rows[0]["final_north"] == rows[1]["final_north"]  # the seed changes nothing in open loop
    bad = subprocess.run([*cmd[:-4], "--keep-runs", "--out", str(tmp_path / "x")], capture_output=True, text=True,
                         timeout=600)
    assert bad.returncode == 2 and "keep-runs" in bad.stderr and len(bad.stderr.strip().splitlines()) == 1
