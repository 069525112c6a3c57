"""Run control shared by one vehicle (:class:`~bulletrov.simulation.Simulation`) and several
(:class:`~bulletrov.fleet.Fleet`): observers and their hooks, ``step`` / ``run`` to the end, the end of a
run after an error or an interrupt, and Ctrl-C / SIGTERM held between two blocks of steps."""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
import time
from typing import Any, Callable, Iterator

from bulletrov._jit import compiling, watch_compiles
from bulletrov.errors import BulletrovError
from bulletrov.observer import HOOKS, Observer, RunEnd, overrides


class RunEnded(BulletrovError):
    """The run has ended (an error stopped it, or it was closed): ``reset()`` starts it again."""


class SteppedRun:
    """A run stepped from outside or to its end. A subclass sets ``k``, ``dt``, ``steps``,
    ``observers``, ``observer_errors``, ``_hooks``, ``_started``, ``_ended`` and ``_signals``, and
    implements ``_start``, ``_advance(target, realtime)``, ``_finish``, ``_end(status, error,
    error_is_config)`` and ``close``."""

    #: the hooks its observers hear
    hooks: tuple[str, ...] = HOOKS
    k: int
    dt: float
    steps: int
    observers: list[Observer]
    observer_errors: list[str]
    _hooks: dict[str, list[Any]]
    _started: bool
    _ended: RunEnd | None
    _signals: Any
    _held_signal: bool
    _max_lag: float

    @property
    def end(self) -> RunEnd | None:
        """How the run ended (None while it goes)."""
        return self._ended

    # -- observers ----------------------------------------------------------------------------------
    def attach(self, observer: Observer) -> Observer:
        """Add an observer (before the first step of a run: it hears the whole run)."""
        if self._started and self._ended is None:
            raise RuntimeError("attach observers before the first step (or after reset())")
        unheard = [h for h in HOOKS if h not in self.hooks and overrides(observer, h)]
        if unheard:
            raise TypeError(f"{type(observer).__name__} implements {', '.join(unheard)}, which {type(self).__name__}'s "
                            f"observers do not hear (they hear {', '.join(self.hooks)}): attach it to a vehicle")
        self.observers.append(observer)
        self._hooks = {h: [getattr(o, h) for o in self.observers if overrides(o, h)] for h in self.hooks}
        return observer

    def _notify(self, hook: str, *args: Any) -> None:
        for fn in self._hooks[hook]:
            fn(self, *args)

    def _tell_end(self, end: RunEnd) -> None:
        """Every observer hears the end, whatever another one does (one broken observer must not cost the
        others their files); failures are kept in :attr:`observer_errors`."""
        for fn in self._hooks["on_end"]:
            try:
                fn(self, end)
            except KeyboardInterrupt:
                raise
            except Exception as e:  # noqa: BLE001
                self.observer_errors.append(f"{type(fn.__self__).__name__}: {type(e).__name__}: {e}")

    # -- the step API -------------------------------------------------------------------------------
    @property
    def t(self) -> float:
        """Simulated time [s]."""
        return self.k * self.dt

    @property
    def done(self) -> bool:
        """The scenario's duration is reached (or the run ended)."""
        return self._ended is not None or self.k >= self.steps

    def step(self, n: int = 1) -> None:
        """Advance ``n`` physics steps (sensors, modules, switches and observers as in a run). An error
        inside ends the run (observers keep what it did) and is raised. Ctrl-C within a call of more
        than one step is held until the block of steps in progress is done (a second one acts at once)."""
        if n < 0:
            raise ValueError(f"step: n must be >= 0, got {n}")
        if self._ended is not None:
            raise RunEnded(f"the run has ended ({self._ended.status}): reset() to start again")
        self._start()
        self._held_signal = False
        with ending_on_failure(self._end, reraise=True, interrupted=self._end_interrupted), \
                (DeferredSignals() if n > 1 else NoSignals()) as signals, self._timing_compiles():
            self._signals = signals
            self._advance(self.k + n)

    def _run_to_end(self, realtime: bool) -> None:
        """The rest of the scenario, then the end of the run (a failure ends it; Ctrl-C is raised again)."""
        if self._ended is None:
            self._start()
            self._held_signal = False
            with ending_on_failure(self._end, reraise=False, interrupted=self._end_interrupted), \
                    DeferredSignals() as signals:
                self._signals = signals
                with self._timing_compiles():
                    self._advance(self.steps, realtime=realtime)
                self._finish()

    def close_run(self) -> None:
        """End the run where it is: the sample at :attr:`t` is the last row; observers finish. A run
        that has not taken a step has nothing to finish (its observers never started)."""
        if self._ended is None and self._started:
            with ending_on_failure(self._end, reraise=False):
                self._finish()

    def fail(self, error: str) -> None:
        """End the run with an error found outside the loop (a driver that gave up, e.g. an external
        controller that stopped answering): status ``error``, observers finish, the log is kept."""
        if self._ended is None:
            self._end("error", error)

    @contextlib.contextmanager
    def _timing_compiles(self) -> Iterator[None]:
        """While inside, the time numba spends compiling (or loading) kernels goes to :attr:`_compile_time`."""
        _listen_to_compiles()
        _stepping.append(self)
        try:
            yield
        finally:
            _stepping.pop()

    def _end_interrupted(self) -> None:
        """The end of a run that Ctrl-C or SIGTERM stopped. A signal held until its block of steps was
        done leaves the run at a step: the sample at :attr:`t` is then the last row, as with
        :meth:`close_run` (a second signal acts at once, inside a block, where there is no such sample)."""
        if self._held_signal and self._ended is None:
            try:
                self._finish_rows()
            except Exception:  # noqa: BLE001 - the run ends interrupted all the same, its log kept
                pass
        self._end("interrupted")

    def interrupt(self) -> None:
        """End the run as interrupted (a driver that caught Ctrl-C or SIGTERM between two calls of
        :meth:`step`): status ``interrupted``, observers finish."""
        if self._ended is None and self._started:
            self._end("interrupted")

    def __enter__(self) -> Any:
        return self

    def __exit__(self, exc_type: object, exc: object, tb: object) -> None:
        if exc_type is not None and getattr(self, "_ended", True) is None and self._started:
            status = "interrupted" if isinstance(exc, KeyboardInterrupt) else "error"
            self._end(status, None if status == "interrupted" else f"{type(exc).__name__}: {exc}")
        self.close()

    def _between_blocks(self, realtime: bool, t0: float, k_start: int) -> None:
        """After a block of steps: a held Ctrl-C or SIGTERM acts now; with ``realtime`` the loop waits
        for the wall clock (which runs from ``t0``, at step ``k_start``) and keeps its largest lag."""
        if self._signals.pending:
            self._held_signal = True  # delivered here, between two blocks: the run is at a step
            self._signals.deliver()
        if realtime:
            lag = (time.perf_counter() - t0) - (self.k - k_start) * self.dt
            if lag < 0.0:
                time.sleep(-lag)
            elif lag > self._max_lag:
                self._max_lag = lag

    # -- what a subclass implements -----------------------------------------------------------------
    def _start(self) -> None:
        raise NotImplementedError

    def _finish_rows(self) -> None:
        """The last row of the run (of every vehicle): the sample at step k, no step taken."""
        raise NotImplementedError

    def _advance(self, target: int, realtime: bool = False) -> None:
        raise NotImplementedError

    def _finish(self) -> None:
        raise NotImplementedError

    def _end(self, status: str, error: str | None = None, error_is_config: bool = False) -> None:
        raise NotImplementedError

    def close(self) -> None:
        raise NotImplementedError


_stepping: list[Any] = []  #: the runs inside their loop, innermost last
_compile_started: list[float] = []
_listening = False


def _listen_to_compiles() -> None:
    """One listener for the process (registering one per call of ``step`` would cost 13 us): it times
    a compilation for the run inside its loop, if any."""
    global _listening
    if _listening or "numba" not in sys.modules:
        return

    def begin() -> None:
        _compile_started.append(time.perf_counter())

    def done() -> None:
        if _compile_started:
            spent = time.perf_counter() - _compile_started.pop()
            if _stepping:
                run = _stepping[-1]
                run._compile_time = getattr(run, "_compile_time", 0.0) + spent

    watch_compiles(begin, done)
    _listening = True


@contextlib.contextmanager
def ending_on_failure(end: Callable[..., None], reraise: bool,
                      interrupted: Callable[[], None] | None = None) -> Iterator[None]:
    """A failure inside ends the run (``end(status, error, error_is_config)``: the outputs keep what it
    did, the end says why; Ctrl-C: ``interrupted()``, or ``end("interrupted")``); Ctrl-C is raised
    again, errors only with ``reraise``."""
    try:
        yield
    except KeyboardInterrupt:
        interrupted() if interrupted is not None else end("interrupted")
        raise
    except BulletrovError as e:
        end("error", str(e), e.config)
        if reraise:
            raise
    except Exception as e:  # keep the log written so far; the caller reports the bug
        end("error", f"{type(e).__name__}: {e}")
        if reraise:
            raise


class DeferredSignals:
    """While the loop runs (in the main thread), SIGINT and a SIGTERM that Python handles are held and
    delivered between two blocks of steps, so that every observer has heard the same steps when the
    run stops; outside the loop they act as before."""

    SIGNALS = tuple(s for s in (getattr(signal, "SIGINT", None), getattr(signal, "SIGTERM", None)) if s is not None)

    def __init__(self) -> None:
        self.pending: list[int] = []
        self._saved: dict[int, Any] = {}

    def __enter__(self) -> "DeferredSignals":
        if threading.current_thread() is threading.main_thread():
            for sig in self.SIGNALS:
                handler = signal.getsignal(sig)
                if callable(handler):  # Python handles it (SIGINT by default, SIGTERM in the CLI)
                    self._saved[sig] = handler
                    signal.signal(sig, self._hold)
        return self

    def _hold(self, signum: int, frame: Any) -> None:
        self.pending.append(signum)
        if len(self.pending) > 1 or compiling():  # a second one (the loop is stuck), or a kernel compiling: act now
            self.deliver()

    def deliver(self) -> None:
        """Restore the handlers and call the held signal's own (it raises KeyboardInterrupt or the like)."""
        self.__exit__()

    def __exit__(self, exc_type: object = None, *exc: object) -> None:
        for sig, handler in self._saved.items():
            signal.signal(sig, handler)
        saved, self._saved = self._saved, {}
        if self.pending and exc_type is None:  # held past the last block: deliver it now
            signum = self.pending.pop(0)
            self.pending.clear()
            saved.get(signum, signal.default_int_handler)(signum, None)


class NoSignals:
    """The signals as they are (a single step, or outside the loop)."""

    pending: list[int] = []

    def __enter__(self) -> "NoSignals":
        return self

    def __exit__(self, *exc: object) -> None:
        pass
