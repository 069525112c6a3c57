"""Compilation of the per-step numerical kernels.

The physics step runs millions of times, and NumPy on 6-vectors costs about a microsecond per
operation; the kernels of ``frames``, ``hydro``, ``thrusters`` and the engines are therefore compiled with
numba and cached on disk. numba's cache does not notice when a kernel's callee in another module
changes, so the cache folder is keyed by a hash of bulletrov's sources: a changed source never runs
stale machine code. ``NUMBA_CACHE_DIR`` still takes precedence. Set ``BULLETROV_NO_JIT=1`` to run the
kernels as plain Python (debugging, coverage); results are the same.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path
from typing import Any, Callable, TypeVar

F = TypeVar("F", bound=Callable[..., Any])

_DISABLED = os.environ.get("BULLETROV_NO_JIT", "") not in ("", "0")
JIT_ENABLED = not _DISABLED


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
    return _DISABLED or bool(os.environ.get("NUMBA_CACHE_DIR")) or (Path(_cache_dir()) / _WARM_MARKER).exists()


def mark_cache_warm() -> None:
    """Note that the kernels of this version are cached (after a run)."""
    if cache_is_warm():
        return
    try:
        folder = Path(_cache_dir())
        folder.mkdir(parents=True, exist_ok=True)
        (folder / _WARM_MARKER).write_text("the kernels of this version of bulletrov are compiled\n")
    except OSError:  # a read-only cache: numba falls back too
        pass


def compile_notice() -> str | None:
    """The one line to show before the first run of this version compiles the kernels (None if warm)."""
    if cache_is_warm():
        return None
    return ("bulletrov: first run of this version: compiling the numerical kernels once (about 15 s; "
            f"cached in {_cache_dir()})")


def watch_compiles(on_start: Callable[[], None], on_end: Callable[[], None]) -> Callable[[], None]:
    """Call ``on_start`` / ``on_end`` around every compilation (or cache load) of a kernel, outermost
    only; returns the function that stops watching. Without JIT nothing compiles."""
    if _DISABLED:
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


if _DISABLED:

    def kernel(func: F) -> F:
        """Return ``func`` unchanged (JIT disabled)."""
        return func

    def inline_kernel(func: F) -> F:
        """Return ``func`` unchanged (JIT disabled)."""
        return func

else:
    import numba

    if not os.environ.get("NUMBA_CACHE_DIR"):
        numba.config.CACHE_DIR = _cache_dir()

    def kernel(func: F) -> F:
        """Compile ``func`` in nopython mode, cached on disk, without fast-math (results stay IEEE)."""
        return numba.njit(cache=True, fastmath=False, nogil=True)(func)  # type: ignore[return-value]

    def inline_kernel(func: F) -> F:
        """:func:`kernel`, inlined into the kernels that call it (numba IR level): a small dispatcher in
        the per-step path costs no call (about 90 ns per call of a function with ten array arguments)."""
        return numba.njit(cache=True, fastmath=False, nogil=True, inline="always")(func)  # type: ignore[return-value]
