"""Compilation of the per-step numerical kernels.

The physics step runs millions of times, and NumPy on 6-vectors costs about a microsecond per
operation; the kernels of ``frames``, ``hydro``, ``thrusters`` and the engines are therefore compiled with
numba and cached on disk. numba's cache does not notice when a kernel's callee in another module
changes, so the cache folder is keyed by a hash of bulletrov's sources: a changed source never runs
stale machine code. ``NUMBA_CACHE_DIR`` still takes precedence.

Loading numba and the cached kernels costs about 0.6 s, more than a run of a thousand steps gains:
``bulletrov run`` of such a run calls :func:`use_interpreted` before any kernel exists, and the kernels
then run as the plain Python functions they are written as. The kernels are written so that both ways
give the same bits (IEEE operations in a fixed order, no fast-math, no BLAS, C-library functions on
scalars, ``math.pow`` or products rather than ``**`` of an integer, which numba squares; float32 array
elements read as ``np.float64``: NumPy 2 keeps float32 * a Python float in float32, numba promotes it,
and numba keeps ``float()`` of a float32 a float32), which the suite checks. ``BULLETROV_JIT=0`` (or ``BULLETROV_NO_JIT=1``) runs them interpreted
always (debugging, coverage), ``BULLETROV_JIT=1`` compiled always.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path
from typing import Any, Callable, TypeVar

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


def compile_notice() -> str | None:
    """The one line to show before the first run of this version compiles the kernels (None if warm)."""
    if cache_is_warm():
        return None
    return ("bulletrov: first run of this version: compiling the numerical kernels once (about 15 s; "
            f"cached in {_cache_dir()})")


def watch_compiles(on_start: Callable[[], None], on_end: Callable[[], None]) -> Callable[[], None]:
    """Call ``on_start`` / ``on_end`` around every compilation (or cache load) of a kernel, outermost
    only; returns the function that stops watching. Without numba loaded nothing compiles."""
    import sys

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


_numba: Any = None


def _njit(**options: Any) -> Callable[[F], F]:
    """numba's njit with the cache folder of this version (numba imported on first use)."""
    global _numba
    if _numba is None:
        import numba

        if not os.environ.get("NUMBA_CACHE_DIR"):
            numba.config.CACHE_DIR = _cache_dir()
        _numba = numba
    return _numba.njit(cache=True, fastmath=False, nogil=True, **options)  # type: ignore[no-any-return]


def kernel(func: F) -> F:
    """Compile ``func`` in nopython mode, cached on disk, without fast-math (results stay IEEE); or
    return it unchanged when the kernels run interpreted."""
    _fix_mode()
    return func if _interpreted else _njit()(func)


def inline_kernel(func: F) -> F:
    """:func:`kernel`, inlined into the kernels that call it (numba IR level): a small dispatcher in
    the per-step path costs no call (about 90 ns per call of a function with ten array arguments)."""
    _fix_mode()
    return func if _interpreted else _njit(inline="always")(func)


def kernel_interpreted_as(python: Callable[..., Any]) -> Callable[[F], F]:
    """:func:`kernel`, with ``python`` in its place when the kernels run interpreted: a NumPy version
    of a loop that would be slow in Python. It must do the same operations in the same order, so
    that the results are the same bits either way."""

    def decorate(func: F) -> F:
        _fix_mode()
        return python if _interpreted else _njit()(func)  # type: ignore[return-value]

    return decorate
