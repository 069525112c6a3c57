"""The output folder of a run (the files are listed in the README, "Outputs")."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import yaml

from bulletrov.config import Scenario


def write_run(out: Path, scenario: Scenario, result, plots: bool,  # type: ignore[no-untyped-def]
               sensors: list | None = None) -> None:
    """Write a run's folder: timeseries.csv, summary.json, scenario.resolved.yaml, and what the run
    produced besides (contacts, sensor CSVs, current.csv, path.csv, plots)."""
    from bulletrov.recording.timeseries import write_timeseries

    out.mkdir(parents=True, exist_ok=True)
    write_timeseries(result, out / "timeseries.csv")
    summary = {
        "scenario": scenario.label,
        "engine": result.engine,
        "vehicle": scenario.vehicle.name,
        "status": "error" if result.error else "ok",
        "error": result.error,
        "steps": result.steps,
        "dt": result.dt,
        "simulated_time": result.simulated_time,
        "wall_time": result.wall_time,
        "real_time_factor": result.real_time_factor if math.isfinite(result.real_time_factor) else None,
        "steps_per_second": result.steps / result.wall_time if result.wall_time > 0 else None,
        "rows": int(result.data.shape[0]),
        "final_state": result.final_state() if result.data.shape[0] else None,
    }
    if result.max_lag is not None:
        summary["realtime"] = {"max_lag": result.max_lag}
    if scenario.world.seabed is not None or scenario.world.obstacles or scenario.world.rocks \
            or scenario.world.pipelines:
        from bulletrov.recording.contacts import contact_summary, write_contacts

        write_contacts(result.contacts, out / "contacts.csv")
        summary["contacts"] = contact_summary(result.contacts)
    if sensors:
        for sensor in sensors:
            sensor.close()
            if sensor.type_name == "camera":
                sensor.write_csv(out / "camera" / f"{sensor.name}.csv")
            else:
                (out / "sensors").mkdir(exist_ok=True)
                sensor.write_csv(out / "sensors" / f"{sensor.name}.csv")
        summary["sensors"] = {s.name: {"type": s.type_name, "samples": len(s.rows)} for s in sensors}
    from bulletrov.recording.metrics import control_summary

    control = control_summary(result)
    if control is not None:
        summary["control"] = control
    if result.extra.get("current"):
        np.savetxt(out / "current.csv", np.array(result.extra["current"]), fmt="%.10g", delimiter=",",
                   header="t,current_north,current_east,current_down", comments="")
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    (out / "scenario.resolved.yaml").write_text(yaml.safe_dump(scenario.resolved(), sort_keys=False))
    path = result.extra.get("path")
    if path is not None:
        np.savetxt(out / "path.csv", np.asarray(path), fmt="%.10g", delimiter=",", header="north,east,down",
                   comments="")
    if plots and result.data.shape[0] > 1:
        from bulletrov.recording.plots import plot_control, plot_run

        plot_run(result, out / "plot.png", title=f"{scenario.label} ({result.engine})")
        if result.extra.get("control_log") is not None:
            plot_control(result, out / "control.png", title=f"{scenario.label} ({result.engine})")


def write_table(path: Path, rows: list[dict], digits: int = 10) -> None:
    """Rows of {column: value} as CSV (columns in order of first appearance; None empty; floats with
    ``digits`` significant digits)."""
    columns = list(dict.fromkeys(k for r in rows for k in r))
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns)
        w.writeheader()
        for r in rows:
            w.writerow({c: "" if r.get(c) is None else (f"{r[c]:.{digits}g}" if isinstance(r[c], float) else r[c])
                        for c in columns})
