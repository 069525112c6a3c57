"""What the commands share: exit codes, the default output folder, the lines an interrupted or a
first (compiling) run prints."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from bulletrov.errors import Terminated

if TYPE_CHECKING:
    from bulletrov.config import Scenario
    from bulletrov.observer import RunEnd

EXIT_OK, EXIT_BUG, EXIT_BAD_INPUT = 0, 1, 2
EXIT_SIGINT, EXIT_SIGTERM = 130, 143  #: 128 + the signal number, as shells report it


def out_dir(args: argparse.Namespace, scenario: "Scenario") -> Path:
    if args.out is not None:
        return Path(args.out)
    stem = scenario.file.stem if scenario.file else "scenario"
    return Path("runs") / stem


def interrupted(e: KeyboardInterrupt, sim, out: Path | None) -> int:  # type: ignore[no-untyped-def]
    """One line on stderr and the exit code of an interrupted run (one stopped before its first step: no folder)."""
    from bulletrov._jit import compile_was_interrupted

    what = "terminated" if isinstance(e, Terminated) else "interrupted"
    if sim.end is None:  # the observers never started
        if out is not None:
            from bulletrov.recording import folder

            folder.abandon(out)
        during = " while compiling the numerical kernels" if compile_was_interrupted() else ""
        kept = " (the kernels compiled so far are cached for the next run)" if compile_was_interrupted() else ""
        print(f"bulletrov: {what}{during}, before the first step: nothing written{kept}", file=sys.stderr)
    else:
        where = f"; outputs so far in {out}" if out is not None else ""
        print(f"bulletrov: {what} at t = {sim.t:g} s{where}", file=sys.stderr)
    return EXIT_SIGTERM if isinstance(e, Terminated) else EXIT_SIGINT


def plot_title(scenario: "Scenario") -> str:
    """How a figure names the scenario: its file's name (as plot.png does), not the installed path."""
    return scenario.file.name if scenario.file else str(scenario.label)


def notice_compiling() -> None:
    """From now on one line on stderr while kernels compile (:func:`bulletrov._jit.announce_compiles`)."""
    from bulletrov._jit import announce_compiles

    announce_compiles()


def report_end(end: "RunEnd | None", observer_errors: list[str], out: Path) -> int | None:
    """The lines on stderr of a run's end (outputs not finished, an error); the exit code of an error, else None."""
    for problem in observer_errors:
        print(f"bulletrov: an output was not finished: {problem}", file=sys.stderr)
    assert end is not None
    if end.error:
        print(f"bulletrov: run stopped: {end.error} (log so far in {out})", file=sys.stderr)
        return EXIT_BAD_INPUT if end.error_is_config else EXIT_BUG
    return None


def speed_text(factor: float | None) -> str:
    """A real-time factor for a run's last line: ``312x``; two significant digits below 10 (``0.49x``)."""
    f = float("inf") if factor is None else float(factor)
    return f"{f:.0f}x" if f >= 10 or f == 0 else f"{f:.2g}x"


def end_line(engine: str, end: "RunEnd", out: Path, what: str = "") -> str:
    """The last line of a run: ``bullet: [what, ]N steps, T s simulated in W s (Fx real time) -> OUT``."""
    msg = (f"{engine}: {what + ', ' if what else ''}{end.steps} steps, {end.t:g} s simulated in "
           f"{end.wall_time:.2f} s ({speed_text(end.real_time_factor or None)} real time) -> {out}")
    if end.max_lag is not None:
        msg += f"; largest lag behind the wall clock {end.max_lag * 1e3:.2f} ms"
    return msg


NAMED_UP_TO = 6  #: a run's last line names its vehicles up to this many


def fleet_label(names: list[str]) -> str:
    """``2 vehicles (rov1, rov2)`` for a run's last line; ``200 vehicles`` beyond :data:`NAMED_UP_TO`."""
    count = f"{len(names)} vehicle{'s' if len(names) != 1 else ''}"
    return f"{count} ({', '.join(names)})" if len(names) <= NAMED_UP_TO else count
