"""Compilation of the per-step numerical kernels (``frames``, ``hydro``, ``thrusters``, the engines) with
numba, cached on disk in a folder keyed by a hash of bulletrov's sources (numba's own cache misses a
changed callee in another module); ``NUMBA_CACHE_DIR`` takes precedence.

Loading numba costs about 0.6 s, more than a short run gains: such a run calls :func:`use_interpreted`
first and the kernels run as the plain Python they are written as, with the same bits (IEEE operations
in a fixed order, no fast-math, no BLAS, products rather than ``**`` of an integer, float32 elements read
as ``np.float64``), which the suite checks. ``BULLETROV_JIT=0`` (or ``BULLETROV_NO_JIT=1``) runs them
interpreted always, ``BULLETROV_JIT=1`` compiled always.

LLVM compiles in long calls that Python's signal handlers wait for, so a kernel called from the main
thread compiles on a worker thread while the main thread waits interruptibly: Ctrl-C or SIGTERM acts at
once, and the kernels finished so far stay cached. A run compiles what it needs before its loop
(:func:`ahead`, :func:`compile_ahead`), announced on stderr by :func:`announce_compiles`.
"""

from __future__ import annotations

import hashlib
import os
import sys
import threading
from pathlib import Path
from typing import Any, Callable, Iterable, TextIO, TypeVar

F = TypeVar("F", bound=Callable[..., Any])

#: ``BULLETROV_JIT``: ``auto`` (default: compiled, unless a command chose interpreted for a short run),
#: ``1`` (always compiled) or ``0`` (always interpreted); ``BULLETROV_NO_JIT=1`` is the same as ``0``.
_SETTING = "0" if os.environ.get("BULLETROV_NO_JIT", "") not in ("", "0") else \
    os.environ.get("BULLETROV_JIT", "auto").strip().lower() or "auto"
_interpreted = _SETTING in ("0", "off", "no", "false", "never")
#: the mode can no longer change: set by the user, or a kernel exists (any other value is ``auto``)
_fixed = _interpreted or _SETTING in ("1", "on", "yes", "true", "always")


def use_interpreted() -> bool:
    """Run this process's kernels as plain Python from now on: for a short run, where loading the
    compiled kernels (about 0.6 s) costs more than it saves; the results are the same bits. Call it
    before any kernel module is imported. Returns whether the kernels run interpreted (False when the
    user asked for compiled kernels, or kernels were made compiled already)."""
    global _interpreted, _fixed
    if not _fixed:
        _interpreted = True
        _fixed = True
    return _interpreted


def kernels_mode() -> str:
    """``compiled`` or ``interpreted``: how this process runs its kernels (summary.json says it)."""
    return "interpreted" if _interpreted else "compiled"


def _fix_mode() -> None:
    global _fixed
    _fixed = True


def _source_hash() -> str:
    """The sources and where they are installed: numba's cache index is keyed by the files' paths
    too, so each install location gets its own cache folder (and its own first-run notice)."""
    h = hashlib.sha1()
    root = Path(__file__).resolve().parent
    h.update(str(root).encode())
    for p in sorted(root.rglob("*.py")):
        h.update(p.relative_to(root).as_posix().encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def _cache_dir() -> str:
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    return str(base / "bulletrov" / "numba" / _source_hash())


_WARM_MARKER = "warm"  #: written in the cache folder once a run has compiled the core kernels


def cache_is_warm() -> bool:
    """Whether a run has compiled and cached the kernels of this version (always true without JIT)."""
    return _interpreted or bool(os.environ.get("NUMBA_CACHE_DIR")) or (Path(_cache_dir()) / _WARM_MARKER).exists()


KEEP_CACHES = 8  #: kernel caches kept (of versions and install locations), the most recently used


def mark_cache_warm() -> None:
    """Note that the kernels of this version are cached (after a run), and when they were last used;
    the first time, remove the caches of other versions beyond the :data:`KEEP_CACHES` most recently
    used (every edit of a source or new install makes a new one, about 7 MB)."""
    if _interpreted or os.environ.get("NUMBA_CACHE_DIR"):
        return
    folder = Path(_cache_dir())
    marker = folder / _WARM_MARKER
    try:
        if marker.exists():
            os.utime(marker)
            return
        folder.mkdir(parents=True, exist_ok=True)
        marker.write_text("the kernels of this version of bulletrov are compiled\n")
        prune_caches(folder.parent, KEEP_CACHES)
    except OSError:  # a read-only cache: numba falls back too
        pass


def prune_caches(base: Path, keep: int) -> list[Path]:
    """Remove the kernel caches in ``base`` (folders named by a source hash) beyond the ``keep`` most
    recently used; returns those removed."""
    import re
    import shutil

    def last_use(p: Path) -> float:
        m = p / _WARM_MARKER
        return (m if m.exists() else p).stat().st_mtime

    caches = [p for p in base.iterdir() if p.is_dir() and re.fullmatch(r"[0-9a-f]{16}", p.name)]
    caches.sort(key=last_use, reverse=True)
    for p in caches[keep:]:
        shutil.rmtree(p, ignore_errors=True)
    return caches[keep:]


def watch_compiles(on_start: Callable[[], None], on_end: Callable[[], None]) -> Callable[[], None]:
    """Call ``on_start`` / ``on_end`` around every compilation of a kernel (a kernel loaded from the
    cache is not compiled), outermost only; returns the function that stops watching. Without numba
    loaded nothing compiles. The calls come from the thread that compiles (see the module docstring)."""
    if "numba" not in sys.modules:  # nothing can compile (a plug-in's own numba counts too)
        return lambda: None
    from numba.core import event

    class _Listener(event.Listener):
        depth = 0

        def on_start(self, ev: Any) -> None:
            self.depth += 1
            if self.depth == 1:
                on_start()

        def on_end(self, ev: Any) -> None:
            self.depth -= 1
            if self.depth == 0:
                on_end()

    listener = _Listener()
    event.register("numba:compile", listener)
    return lambda: event.unregister("numba:compile", listener)


# -- compiling off the main thread, ahead of the loop -------------------------------------------------
_workers: list[threading.Thread] = []  #: compilations in progress on worker threads
_interrupted_compile: BaseException | None = None  #: what stopped this process's wait for a compilation


def compiling() -> bool:
    """Whether a kernel is being compiled (or loaded) on a worker thread: the main thread waits for it,
    interruptibly, so a held Ctrl-C would wait as long (see :class:`bulletrov.signals.DeferredSignals`)."""
    return any(t.is_alive() for t in _workers)


def compile_was_interrupted() -> BaseException | None:
    """What stopped this process while it waited for a kernel's compilation (KeyboardInterrupt for
    Ctrl-C, or the like for SIGTERM), else None."""
    return _interrupted_compile


def _off_main_thread(work: Callable[..., Any], *args: Any) -> Any:
    """``work(*args)`` on a worker thread while the main thread waits (a signal's exception, e.g.
    KeyboardInterrupt, is raised here at once and the worker is left to finish or to die with the
    process); on any other thread, ``work(*args)`` right there."""
    if threading.current_thread() is not threading.main_thread():
        return work(*args)
    box: dict[str, Any] = {}

    def run() -> None:
        try:
            box["result"] = work(*args)
        except BaseException as e:  # noqa: BLE001 - raised again in the waiting thread
            box["error"] = e

    worker = threading.Thread(target=run, name="bulletrov-compile", daemon=True)
    _workers[:] = [t for t in _workers if t.is_alive()] + [worker]
    try:
        worker.start()  # (it waits for the thread to run: a signal may come here too)
        while worker.is_alive():
            worker.join(0.25)  # a signal interrupts the wait: its handler runs here
    except BaseException as e:
        global _interrupted_compile
        _interrupted_compile = e
        if _display is not None:  # the worker's compile goes on, unannounced
            _display.silenced = True
        raise
    if "error" in box:
        raise box["error"]
    return box["result"]


def _interruptible(dispatcher: Any) -> Any:
    """``dispatcher`` (a numba dispatcher) compiling each new signature called from Python on a
    worker thread (:func:`_off_main_thread`); calls of compiled signatures are not touched."""
    compile_for_args = dispatcher._compile_for_args

    def compile_off_main(*args: Any, **kws: Any) -> Any:
        return _off_main_thread(lambda: compile_for_args(*args, **kws))

    dispatcher._compile_for_args = compile_off_main
    return dispatcher


_ahead: list[tuple[Any, tuple[Any, ...]]] = []  #: (kernel, argument types) noted for compile_ahead


def ahead(kernel_: Any, *args: Any) -> None:
    """Note that this process's run will call ``kernel_`` with arguments of the types of ``args``
    (the values do not matter, only their types, array layouts included): :func:`compile_ahead`
    compiles it before the loop. Nothing when the kernels run interpreted."""
    if _interpreted or not hasattr(kernel_, "overloads"):
        return
    types = tuple(_numba.typeof(a) for a in args)
    if types not in kernel_.overloads:
        _ahead.append((kernel_, types))


#: the display of compiles on stderr (None: say nothing; see announce_compiles)
_display: "_CompileDisplay | None" = None


def announce_compiles(stream: TextIO | None = None, first_run: bool | None = None) -> None:
    """From now on say on ``stream`` (stderr by default) when kernels compile: one line as the first
    one starts (a kernel loaded from the cache says nothing), ``bulletrov: compiling numerical kernels
    (first run of this version; cached afterwards)``; on a terminal with the kernels done out of those
    known, updated in place (``compiling 9 numerical kernels (...) [3/9]``: those compiled so far and
    those :func:`compile_ahead` has still to do).
    ``first_run``: whether this version's cache was empty (default: it is not warm yet)."""
    global _display
    if _interpreted or _display is not None:
        return
    _display = _CompileDisplay(stream if stream is not None else sys.stderr,
                               not cache_is_warm() if first_run is None else first_run)
    _display.listen()


class _CompileDisplay:
    """The one line of :func:`announce_compiles`."""

    def __init__(self, stream: TextIO, first_run: bool) -> None:
        self.stream, self.first_run = stream, first_run
        self.done = 0  #: kernels compiled since the line was shown
        self.pending = 0  #: kernels still to come in compile_ahead (some may load from the cache)
        self.shown = False
        self.active = False  #: a kernel is compiling
        self.tty = bool(getattr(stream, "isatty", lambda: False)())
        self._width = 0
        self._listening = False
        self.silenced = False  #: the run was interrupted: a compile left on its worker says nothing

    def listen(self) -> None:
        """Hear numba's compiles (once numba is loaded: also called when it is)."""
        if not self._listening and "numba" in sys.modules:
            watch_compiles(self._started, self._ended)
            self._listening = True

    def _text(self) -> str:
        why = f"({'first run of this version; ' if self.first_run else ''}cached afterwards)"
        if not self.tty:  # one line in a log: what is going on, no count
            return f"bulletrov: compiling numerical kernels {why}"
        total = self.done + self.pending + self.active
        return f"bulletrov: compiling {total} numerical kernel{'s' if total != 1 else ''} {why} [{self.done}/{total}]"

    def _started(self) -> None:
        self.active = True
        if not self.shown and not self.silenced:
            self.shown = True
            self._write(end="" if self.tty else "\n")

    def _ended(self) -> None:
        self.active = False
        self.done += 1
        if self.tty and not self.silenced:
            self._write(end="")

    def set_pending(self, n: int) -> None:
        """``n`` kernels are still to come (a kernel loaded from the cache leaves the count unseen)."""
        self.pending = n

    def finish(self) -> None:
        """The kernels before the loop are ready: end the line (on a terminal); a later compile (a
        kernel first needed inside the loop) shows it again."""
        if self.shown and self.tty:
            self.pending = 0
            self._write(end="\n")
        self.shown = False
        self.done = self.pending = 0

    def _write(self, end: str) -> None:
        try:
            text = self._text()
            if self.tty:  # over the line shown before
                text, self._width = "\r" + text.ljust(self._width), max(self._width, len(text))
            self.stream.write(text + end)
            self.stream.flush()
        except (OSError, ValueError):  # a closed or broken stream: the run goes on
            pass


def compile_ahead(warm_ups: Iterable[Callable[[], Any]] = ()) -> None:
    """Compile (or load from the cache) the kernels that the ``warm_ups`` make (calls that compile
    what they need: the engine's step), then those noted with :func:`ahead`, on a worker thread:
    Ctrl-C or SIGTERM stops it at once (the exception is raised here), and what is compiled stays
    cached. A run calls it before its loop."""
    uses = [] if _interpreted else list(dict.fromkeys((k, t) for k, t in _ahead if t not in k.overloads))
    _ahead.clear()
    display = _display
    try:
        if display is not None:
            display.set_pending(len(uses))
        for w in warm_ups:
            w()  # its kernels compile off the main thread (_interruptible)
        for i, (k, types) in enumerate(uses):
            if display is not None:
                display.set_pending(len(uses) - i - 1)  # this one counts while it compiles
            _off_main_thread(k.compile, types)
    finally:
        if display is not None:
            display.finish()


_numba: Any = None


def _njit(**options: Any) -> Callable[[F], F]:
    """numba's njit with the cache folder of this version (numba imported on first use), compiling
    off the main thread (:func:`_interruptible`)."""
    global _numba
    if _numba is None:
        import numba

        if not os.environ.get("NUMBA_CACHE_DIR"):
            numba.config.CACHE_DIR = _cache_dir()
        _numba = numba
        if _display is not None:
            _display.listen()
    njit = _numba.njit(cache=True, fastmath=False, nogil=True, **options)
    return lambda func: _interruptible(njit(func))  # type: ignore[no-any-return]


def _kernel_decorator(**options: Any) -> Callable[[F], F]:
    def decorate(func: F) -> F:
        _fix_mode()
        return func if _interpreted else _njit(**options)(func)

    return decorate


#: compile ``func`` in nopython mode, cached on disk, without fast-math (results stay IEEE); unchanged
#: when the kernels run interpreted
kernel = _kernel_decorator()
#: :func:`kernel` with IEEE divisions (numba's ``error_model="numpy"``: no zero-divisor branch, so LLVM
#: can vectorise loops that divide); the kernel must not divide by zero (then the bits are the same)
ieee_kernel = _kernel_decorator(error_model="numpy")
#: :func:`kernel`, inlined into the kernels that call it: a small dispatcher in the per-step path costs
#: no call (about 90 ns per call of a function with ten array arguments)
inline_kernel = _kernel_decorator(inline="always")
#: :func:`kernel` with ``parallel=True``: its ``prange`` loops (:func:`parallel_range`) run over the cores
#: (``NUMBA_NUM_THREADS``); interpreted, a plain loop. Divisions as :func:`ieee_kernel`.
parallel_kernel = _kernel_decorator(parallel=True, error_model="numpy")


def kernel_interpreted_as(python: Callable[..., Any]) -> Callable[[F], F]:
    """:func:`kernel`, with ``python`` in its place when the kernels run interpreted: a NumPy version
    of a loop that would be slow in Python. It must do the same operations in the same order, so
    that the results are the same bits either way."""

    def decorate(func: F) -> F:
        _fix_mode()
        return python if _interpreted else _njit()(func)  # type: ignore[return-value]

    return decorate


def parallel_range() -> Any:
    """``numba.prange`` for the loops of a :func:`parallel_kernel` (``range`` when interpreted)."""
    if _interpreted:
        return range
    import numba

    return numba.prange
