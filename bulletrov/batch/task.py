"""One run of a sweep as a pure task: the scenario's content, its overrides in; its row (and files) out.

:func:`run_task` is what a Dask worker executes. It never raises for a run that fails by itself: the
failure is the row's status and error, so the scheduler does not retry it (only a worker's death loses
a task, and Dask re-runs it elsewhere).
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

#: figures of a run's control summary copied into the table
FIGURES = ("rms_distance_to_path", "max_distance_to_path", "mean_abs_cross_track", "rms_depth_error",
           "rms_heading_error_deg", "closest_to_last_waypoint", "time_at_closest")
#: the final pose of a run, in the table after the figures
FINAL = ("final_north", "final_east", "final_down", "final_yaw_deg")
#: the columns a task's row has, in order
ROW_COLUMNS = ("status", "error", "real_time_factor", *FIGURES, *FINAL)


@dataclass(frozen=True)
class RunSpec:
    """Everything a worker needs for one run: ``raw``, the scenario's content as the client read it; ``file``
    (absolute) labels errors and anchors the relative paths it names (the worker must see them there)."""

    raw: dict[str, Any]
    file: str
    overrides: tuple[str, ...]
    keep_files: bool = False  #: also return the run folder's files (``--keep-runs``)
    version: str = ""  #: the client's bulletrov version; a worker with another refuses the run


@dataclass
class TaskResult:
    """A task's answer: the row (:data:`ROW_COLUMNS`), with ``keep_files`` the run folder {path: bytes}."""

    row: dict[str, Any]
    files: dict[str, bytes] | None = None


def _failed(message: str) -> TaskResult:
    return TaskResult({"status": "error", "error": message})


def run_task(spec: RunSpec) -> TaskResult:
    """Run one scenario and return its row of figures (see the module docstring)."""
    import bulletrov

    if spec.version and spec.version != bulletrov.__version__:
        return _failed(f"the worker has bulletrov {bulletrov.__version__}, the client {spec.version}")
    try:
        if not spec.keep_files:
            return TaskResult(_run(spec, None))
        with tempfile.TemporaryDirectory(prefix="bulletrov-run-") as tmp:
            out = Path(tmp) / "run"
            row = _run(spec, out)
            return TaskResult(row, _read_folder(out))
    except Exception as e:  # the run's own failure: reported in its row, never retried
        return _failed(f"{type(e).__name__}: {e}")


def _run(spec: RunSpec, out: Path | None) -> dict[str, Any]:
    from bulletrov.config.loading import load_scenario_dict
    from bulletrov.recording.outputs import RunFolder
    from bulletrov.simulation import Simulation

    sc = load_scenario_dict(spec.raw, Path(spec.file), list(spec.overrides))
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


def _read_folder(out: Path) -> dict[str, bytes]:
    from bulletrov.recording.folder import LOCK

    if not out.is_dir():
        return {}
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("*"))
            if p.is_file() and p.name != LOCK}


def write_folder(files: dict[str, bytes], folder: Path) -> None:
    """Write a task's run folder files under ``folder`` (on the client)."""
    for name, data in files.items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
