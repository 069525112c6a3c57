"""Output folders: checked before anything runs, replaced whole when they hold an earlier run, never
shared by two runs at once.

A run folder holds a marker file (:data:`MARKER`) and, while a run writes it, a lock (:data:`LOCK`)
with the writer's process id. A folder locked by a living process is refused, one with an earlier run
emptied, a non-empty one that is not a run refused unless ``overwrite``.
"""

from __future__ import annotations

import contextlib
import os
import shutil
from pathlib import Path

from bulletrov.errors import ConfigError

MARKER = ".bulletrov-run"
LOCK = ".bulletrov-lock"


def _locked_by(folder: Path) -> int | None:
    """The process id of a living process holding the folder's lock (not this one), else None."""
    try:
        pid = int((folder / LOCK).read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return None
    if pid == os.getpid():
        return None
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return None  # a stale lock: its run was killed
    except PermissionError:
        return pid
    return pid


def prepare(folder: Path, overwrite: bool = False, key: str = "--out", marker: bool = True) -> None:
    """Make ``folder`` an empty run folder locked by this process; ``marker=False``: no marker (capture)."""
    folder = Path(folder)
    where = "command line"
    try:
        folder.stat()
    except (FileNotFoundError, NotADirectoryError):  # made below (or refused there)
        pass
    except OSError as e:  # a name too long, a loop of links, a folder that may not be looked into
        raise ConfigError(f"cannot use {folder}: {(e.strerror or str(e)).lower()}", where, key) from None
    if folder.exists() and not folder.is_dir():
        raise ConfigError(f"{folder} is a file, not a folder", where, key)
    if folder.is_dir():
        pid = _locked_by(folder)
        if pid is not None:
            raise ConfigError(f"{folder} is being written by another bulletrov run (process {pid})", where, key)
        contents = list(folder.iterdir())
        is_run = ((folder / MARKER).exists() or (folder / "scenario.resolved.yaml").exists()
                  or [p.name for p in contents if p.name != LOCK] == ["camera"])  # a capture
        if contents and not is_run and not overwrite:
            raise ConfigError(f"{folder} holds files that are not a bulletrov run (give --overwrite to replace "
                              "them)", where, key)
        for p in contents:
            try:
                shutil.rmtree(p) if p.is_dir() and not p.is_symlink() else p.unlink()
            except OSError as e:
                raise ConfigError(f"cannot clear {p}: {e.strerror}", where, key) from None
    else:
        try:
            folder.mkdir(parents=True)
        except OSError as e:
            raise ConfigError(f"cannot create {folder}: {e.strerror}", where, key) from None
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ConfigError(f"{folder} is not writable", where, key)
    try:
        if marker:
            (folder / MARKER).write_text("a bulletrov run folder: bulletrov replaces its contents on the next run\n")
        (folder / LOCK).write_text(f"{os.getpid()}\n")
    except OSError as e:
        raise ConfigError(f"cannot write in {folder}: {e.strerror}", where, key) from None


def reopen(folder: Path, key: str = "--out") -> None:
    """Lock an existing run folder to go on writing it, keeping its contents (``batch --resume``)."""
    folder = Path(folder)
    where = "command line"
    if not (folder / MARKER).is_file():
        raise ConfigError(f"{folder} is not a bulletrov run folder: nothing to resume", where, key)
    pid = _locked_by(folder)
    if pid is not None:
        raise ConfigError(f"{folder} is being written by another bulletrov run (process {pid})", where, key)
    try:
        (folder / LOCK).write_text(f"{os.getpid()}\n")
    except OSError as e:
        raise ConfigError(f"cannot write in {folder}: {e.strerror}", where, key) from None


def release(folder: Path) -> None:
    """Remove this process's lock from ``folder``."""
    lock = Path(folder) / LOCK
    with contextlib.suppress(OSError, IndexError):
        if lock.read_text().split()[0] == str(os.getpid()):
            lock.unlink()


def abandon(folder: Path) -> None:
    """Undo :func:`prepare` after bad input found later (the folder goes too when nothing else is in it)."""
    folder = Path(folder)
    release(folder)
    with contextlib.suppress(OSError):
        (folder / MARKER).unlink(missing_ok=True)
        folder.rmdir()
