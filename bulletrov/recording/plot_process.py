"""Plots drawn in a helper process, so that importing matplotlib overlaps the run and the figures
render on the other core.

The helper is forked when the run starts, receives the run's decimated rows at the end, writes the PNGs
and answers (the files exist when the command returns). It ignores Ctrl-C (the run finishes its outputs,
then asks for the plots) and exits when the run goes away. Without fork the run draws them itself.
"""

from __future__ import annotations

import atexit
import gc
import multiprocessing
import os
import signal
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from bulletrov.result import RunResult

TIMEOUT = 300.0  #: [s] the longest the run waits for its plots


def draw(out: Path, label: str, result: "RunResult | dict[str, RunResult]") -> None:
    """plot.png (and control.png with a control section) of a run; fleet.png of several (a dict by name)."""
    from bulletrov.recording.plots import plot_control, plot_fleet, plot_run

    if isinstance(result, dict):
        plot_fleet(result, out / "fleet.png", title=label)
        return
    plot_run(result, out / "plot.png", title=f"{label} ({result.engine})")
    if result.control_log is not None:
        plot_control(result, out / "control.png", title=f"{label} ({result.engine})")


def _warm_up() -> None:
    """Import matplotlib and draw a throw-away figure (the fonts and caches the first real one would load)."""
    import io

    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(3, 2))
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    ax.plot([0.0, 1.0], [0.0, 1.0], label="x")
    ax.set(title="warm-up", xlabel="t [s]", ylabel="[m]")
    ax.legend(fontsize=7)
    fig.savefig(io.BytesIO(), format="png", dpi=20)


def _serve(conn: Any, parent_end: Any) -> None:
    parent_end.close()  # the run's end: when the run dies, recv() then sees the end of the pipe
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the whole process group
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not the run's handler (forked with it)
    gc.disable()  # a short life, one figure: the collector's passes over matplotlib's import cost 5%
    from bulletrov._jit import use_interpreted

    use_interpreted()  # never numba here: the run sends the rows' Euler angles (when it forked first)
    _warm_up()  # the slow part, while the run goes
    import bulletrov.result  # noqa: F401 - what the run's answer unpickles into
    from bulletrov.recording.plots import FIGURE_KINDS, prepare_figure

    for kind in FIGURE_KINDS:  # the figures, ready for their lines, until the run asks for them
        if conn.poll(0):
            break
        prepare_figure(kind)

    while True:  # one run's figures, or (a fleet's pool) several runs' one after another
        try:
            out, label, result = conn.recv()
        except (EOFError, OSError):
            return
        try:
            draw(out, label, result)
            conn.send(None)
        except Exception as e:  # noqa: BLE001 - reported by the run
            conn.send(f"{type(e).__name__}: {e}")


_spare: "PlotProcess | None" = None


def prestart() -> None:
    """Start a helper now, for the next run to take (matplotlib loads while the scenario and the engine do)."""
    global _spare
    if _spare is None:
        _spare = PlotProcess()
        atexit.register(discard_spare)


def discard_spare() -> None:
    """End the helper started by :func:`prestart`, unused (a run that draws nothing)."""
    global _spare
    if _spare is not None:
        _spare.close()
        _spare = None


def take() -> "PlotProcess":
    """The helper started by :func:`prestart`, or a new one."""
    global _spare
    helper, _spare = _spare, None
    return helper if helper is not None else PlotProcess()


class PlotProcess:
    """One helper process that draws one run's plots."""

    def __init__(self) -> None:
        self._conn: Any = None
        self._proc: Any = None
        self._used = False
        self.pending = 0  #: figures asked for and not yet answered
        self._problems: list[str] = []
        if "fork" in multiprocessing.get_all_start_methods():
            ctx = multiprocessing.get_context("fork")
            self._conn, child = ctx.Pipe()
            self._proc = ctx.Process(target=_serve, args=(child, self._conn), daemon=True, name="bulletrov-plots")
            self._proc.start()
            child.close()

    def draw(self, out: Path, label: str, result: "RunResult | dict[str, RunResult]") -> None:
        """:func:`draw` in the helper when there is one; RuntimeError if that failed."""
        self.submit(out, label, result)
        try:
            self.wait()
        finally:
            self.close()

    def submit(self, out: Path, label: str, result: "RunResult | dict[str, RunResult]") -> None:
        """Ask the helper for :func:`draw` and go on (:meth:`wait` for it); without a helper, draw now."""
        if self._proc is None:
            try:
                draw(out, label, result)
            except Exception as e:  # noqa: BLE001 - raised by wait(), as a helper's failure is
                self._problems.append(f"{type(e).__name__}: {e}")
            return
        self._used = True
        for r in (result.values() if isinstance(result, dict) else [result]):
            r.euler()  # computed here, where the kernels are loaded (the helper never loads numba)
        try:
            self._conn.send((out, label, result))
            self.pending += 1
        except (OSError, BrokenPipeError):
            self._problems.append("the plotting process died")

    def wait(self) -> None:
        """Until the figures asked for are drawn; RuntimeError with the first failure."""
        try:
            while self.pending:
                if not self._conn.poll(TIMEOUT):
                    raise RuntimeError(f"the plots took more than {TIMEOUT:g} s")
                problem = self._conn.recv()
                self.pending -= 1
                if problem:
                    self._problems.append(problem)
        except (EOFError, OSError, BrokenPipeError):
            self.pending = 0
            self._problems.append("the plotting process died")
        problems, self._problems = self._problems, []
        if problems:
            raise RuntimeError(problems[0])

    def close(self) -> None:
        """End the helper (at once when it was not asked to draw)."""
        if self._conn is not None:
            self._conn.close()
            self._conn = None
        if self._proc is not None:
            self._proc.join(timeout=0.0 if not self._used else 5.0)
            if self._proc.is_alive():
                self._proc.kill()
                self._proc.join()
            self._proc = None


class PlotPool:
    """Helpers that draw several runs' figures at once (a fleet: each vehicle's plots and fleet.png), as
    many as there are processors or figures, whichever is fewer: a helper each would import matplotlib
    once per vehicle, and one helper would draw them one after the other."""

    def __init__(self, figures: int) -> None:
        n = max(1, min(figures, os.cpu_count() or 1))
        self.helpers = [take()] + [PlotProcess() for _ in range(n - 1)]

    def submit(self, out: Path, label: str, result: "RunResult | dict[str, RunResult]") -> None:
        """:meth:`PlotProcess.submit` to the helper with the fewest figures to draw."""
        min(self.helpers, key=lambda h: h.pending).submit(out, label, result)

    def wait(self) -> None:
        """Every figure drawn, every helper ended; RuntimeError with the first failure."""
        problems = []
        for h in self.helpers:
            try:
                h.wait()
            except RuntimeError as e:
                problems.append(e)
            finally:
                h.close()
        if problems:
            raise problems[0]
