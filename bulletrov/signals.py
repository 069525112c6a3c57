"""Ctrl-C and SIGTERM while a run steps: held between two blocks of steps, and the end of a run after an
error or an interrupt (:func:`ending_on_failure`)."""

from __future__ import annotations

import contextlib
import signal
import threading
from typing import Any, Callable, Iterator

from bulletrov._jit import compiling
from bulletrov.errors import BulletrovError


@contextlib.contextmanager
def ending_on_failure(end: Callable[..., None], reraise: bool,
                      interrupted: Callable[[], None] | None = None) -> Iterator[None]:
    """A failure inside ends the run (``end(status, error, error_is_config)``; Ctrl-C: ``interrupted()`` or
    ``end("interrupted")``); Ctrl-C is raised again, errors only with ``reraise``."""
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
    delivered between two blocks of steps, so that every observer has heard the same steps."""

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
