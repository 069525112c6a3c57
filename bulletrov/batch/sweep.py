"""A sweep from start to end: validate the design, open the folder (or reopen it to resume), run the
missing runs on Dask, stream their rows into batch.csv, and write the report.

The design is checked by its shape before anything is written: the scenario with each value of each
``--vary`` (the other keys at their first value) and the smallest and largest seed, at most
:data:`MAX_CHECKS` loads (long axes by values spread evenly), so the first run starts within seconds;
a value left unchecked, or a combination bad only together, fails its own run, in its row. The runs are
made as they are submitted, a few per worker ahead, so memory stays flat.

Files: ``batch.csv`` (a row per finished run), ``batch.json`` (the sweep, its status and statistics),
``batch_FIGURE.png`` (the report plots) and with ``keep_runs`` each run's folder ``run_NNN/``.
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator

from bulletrov.batch import report
from bulletrov.batch.design import Design, PlannedRun, dump, iter_plan
from bulletrov.batch.table import RowStream, columns, read_rows, rewrite_in_order
from bulletrov.batch.task import RunSpec, TaskResult, write_folder
from bulletrov.errors import ConfigError
from bulletrov.recording import folder as run_folder

#: simulated seconds of the run that compiles the kernels on a cold cache
WARM_UP_S = 1.0
#: most scenario loads that check a design before it starts (about 5-10 ms each)
MAX_CHECKS = 200


@dataclass
class SweepOutcome:
    """Every finished row, the runs planned, the runs this call submitted, the interrupt (None: complete)."""

    rows: list[dict[str, Any]]
    planned: int
    ran: int
    interrupted: KeyboardInterrupt | None = None


def _validated(scenario: str, overrides: list[str], design: Design) -> tuple[dict[str, Any], Path]:
    """The scenario's raw content and file, read once; the design checked by its shape."""
    from bulletrov.config.loading import load_scenario_dict, read_yaml, scenario_path

    file = scenario_path(scenario)
    raw = read_yaml(file, "scenario file")
    load_scenario_dict(raw, file, overrides)
    checked: set[tuple[str, ...]] = set()
    for values, seed in design.representatives(MAX_CHECKS):
        run = tuple([f"{k}={dump(v)}" for k, v in values.items()] + ([] if seed is None else [f"simulation.seed={seed}"]))
        if run not in checked:
            checked.add(run)
            load_scenario_dict(raw, file, [*overrides, *run])
    return raw, file


def _resumable(out: Path, sweep: dict[str, Any], header: list[str], design: Design) -> list[dict[str, str]]:
    """The rows an earlier call of the same sweep finished in ``out`` (ConfigError if it is another)."""
    where = ("command line", "--resume")
    try:
        before = json.loads((out / "batch.json").read_text())
    except (OSError, ValueError):
        raise ConfigError(f"{out} holds no batch.json of a sweep to resume", *where) from None
    theirs = {k: before.get(k) for k in sweep}
    if theirs != sweep:
        what = next(k for k in sweep if theirs[k] != sweep[k])
        raise ConfigError(f"{out} holds another sweep (its {what} differs): resume it with the same arguments",
                          *where)
    if not (out / "batch.csv").is_file():
        return []
    have, rows = read_rows(out / "batch.csv")
    if have and have != header:
        raise ConfigError(f"{out / 'batch.csv'} has other columns than this sweep", *where)
    keys = {r.key for r in iter_plan(design)}
    if any(r.get("key") not in keys for r in rows):
        raise ConfigError(f"{out / 'batch.csv'} holds runs that are not in this sweep", *where)
    first: dict[str, dict[str, str]] = {}
    for r in rows:  # a key twice (never written so, but a hand-edited file): its first row
        first.setdefault(r["key"], r)
    return list(first.values())


def _open(out: Path, resume: bool, overwrite: bool) -> None:
    run_folder.reopen(out) if resume else run_folder.prepare(out, overwrite=overwrite)


def _warm_kernels(raw: dict[str, Any], file: Path, overrides: list[str], notice: Callable[[], None] | None) -> None:
    """On a cold kernel cache, compile the kernels here before the local workers are forked (they inherit them)."""
    from bulletrov._jit import cache_is_warm
    from bulletrov.batch.task import run_task

    if cache_is_warm() or sys.platform != "linux":
        return
    if notice is not None:
        notice()
    run_task(RunSpec(raw, str(file), (*overrides, f"simulation.duration={WARM_UP_S:g}")))


def run_batch(scenario: str, overrides: list[str], design: Design, out: Path, jobs: int = 2,
              scheduler: str | None = None, keep_runs: bool = False, progress: bool = True,
              overwrite: bool = False, resume: bool = False, plots: bool = True,
              notice: Callable[[], None] | None = None, engine: str | None = None) -> SweepOutcome:
    """Run the sweep: bad input is a ConfigError before anything is written, an interrupt keeps the finished
    rows; ``notice`` before kernels are compiled; ``engine="batched"``: the runs the batched engine can take
    first, in this process (:mod:`bulletrov.batch.batched`), the others on Dask."""
    import bulletrov
    from bulletrov.batch import dask_exec

    out = Path(out)
    total = design.size
    raw, file = _validated(scenario, overrides, design)
    varied = [v.key for v in design.varies]
    header = columns(varied)
    sweep = {"scenario": scenario if not Path(scenario).is_file() else str(file), "overrides": list(overrides),
             "design": design.describe()}
    done = _resumable(out, sweep, header, design) if resume else []
    taken = 0
    if engine == "batched":
        if keep_runs:
            raise ConfigError("the batched engine writes no run folders: leave out --keep-runs", "command line",
                              "--engine")
        _open(out, resume, overwrite)
        try:
            report.write_json(out / "batch.json", report.summary(sweep, done, "running"))
            finished = {r["key"] for r in done}
            rest, taken = _run_batched(raw, file, overrides, [r for r in iter_plan(design) if r.key not in finished],
                                       out, header)
        except BaseException:
            run_folder.release(out)
            raise
        if not rest:
            return _finish(out, sweep, header, total, plots, varied, scenario, taken, None)
        run_folder.release(out)
        resume, done = True, _resumable(out, sweep, header, design)
    if scheduler is not None:
        conn = dask_exec.connect(scheduler, jobs)  # an unreachable scheduler is bad input: before any file
        try:
            _open(out, resume, overwrite)
        except BaseException:
            conn.close()
            raise
    else:
        _open(out, resume, overwrite)
        try:
            _warm_kernels(raw, file, [*overrides, *next(iter_plan(design)).overrides], notice)
            conn = dask_exec.connect(None, jobs)
        except BaseException:
            run_folder.release(out)
            raise
    try:
        try:
            report.write_json(out / "batch.json", report.summary(sweep, done, "running"))
            finished = {r["key"] for r in done}
            todo = _Counted(r for r in iter_plan(design) if r.key not in finished)
            specs = ((r, RunSpec(raw, str(file), (*overrides, *r.overrides), keep_runs, bulletrov.__version__))
                     for r in todo)
            interrupted = _stream(conn.client, specs, out, header, total=total, done=len(done),
                                  progress=progress, keep=keep_runs)
        finally:
            conn.close()
    except BaseException:
        run_folder.release(out)
        raise
    return _finish(out, sweep, header, total, plots, varied, scenario, taken + todo.count, interrupted)


def _finish(out: Path, sweep: dict[str, Any], header: list[str], total: int, plots: bool, varied: list[str],
            scenario: str, ran: int, interrupted: KeyboardInterrupt | None) -> SweepOutcome:
    """batch.csv in run order, batch.json and the report (a complete sweep), the folder released."""
    try:
        _, rows = read_rows(out / "batch.csv")
        complete = interrupted is None and len(rows) == total
        if complete:
            rewrite_in_order(out / "batch.csv", header, rows)
            rows.sort(key=lambda r: int(r["run"]))
        report.write_json(out / "batch.json", report.summary(sweep, rows, "done" if complete else "interrupted"))
        if complete and plots:
            report.plot_report(out, rows, varied, title=Path(scenario).stem)
    finally:
        run_folder.release(out)
    return SweepOutcome(rows, total, ran, interrupted)


def _run_batched(raw: dict[str, Any], file: Path, overrides: list[str], runs: list[PlannedRun], out: Path,
                 header: list[str]) -> tuple[list[PlannedRun], int]:
    """The runs the batched engine takes, run and appended to batch.csv; (the others, how many it ran)."""
    from bulletrov.batch.batched import run_batched, split

    taken, rest = split(raw, file, overrides, runs)
    stream = RowStream(out / "batch.csv", header)
    try:
        for r, result in run_batched(taken):
            _record(stream, r, result, out, False)
    finally:
        stream.close()
    return rest, len(taken)


class _Counted:
    """An iterator that counts what it has handed out."""

    def __init__(self, items: Iterator[PlannedRun]) -> None:
        self._items = items
        self.count = 0

    def __iter__(self) -> "_Counted":
        return self

    def __next__(self) -> PlannedRun:
        item = next(self._items)
        self.count += 1
        return item


def _stream(client: Any, specs: Iterable[tuple[PlannedRun, RunSpec]], out: Path, header: list[str], total: int,
            done: int, progress: bool, keep: bool) -> KeyboardInterrupt | None:
    """Run the specs, appending each finished row to batch.csv; the interrupt that stopped it, if any."""
    from bulletrov.batch import dask_exec

    stream = RowStream(out / "batch.csv", header)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=total, initial=done, unit="run", leave=False, dynamic_ncols=True)
    failed, pending = 0, total - done
    gen = dask_exec.run_all(client, specs)
    try:
        for r, result in gen:
            _record(stream, r, result, out, keep)
            pending -= 1
            failed += result.row.get("status") != "ok"
            if bar is not None:
                bar.set_postfix_str(f"{failed} failed, {min(pending, dask_exec.threads(client))} running",
                                    refresh=False)
                bar.update(1)
        return None
    except KeyboardInterrupt as e:
        return e
    finally:
        gen.close()
        stream.close()
        if bar is not None:
            bar.close()


def _record(stream: RowStream, r: PlannedRun, result: TaskResult, out: Path, keep: bool) -> None:
    """One finished run: its folder (``keep``) first, then its row (the row says the run is done)."""
    if keep and result.files is not None:
        write_folder(result.files, out / f"run_{r.index:03d}")
    stream.append({"run": r.index, "key": r.key, **{k: dump(v) for k, v in r.values.items()}, "seed": r.seed,
                   **result.row})
