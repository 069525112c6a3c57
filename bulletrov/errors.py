"""Typed errors. A :class:`ConfigError` becomes one line on stderr and exit code 2 in the CLI."""

from __future__ import annotations

from pathlib import Path


class BulletrovError(Exception):
    """Base class of bulletrov's own errors."""


class ConfigError(BulletrovError):
    """Bad input: a file that cannot be read, or a key with a wrong value.

    ``str(err)`` is one line: ``FILE: KEY: MESSAGE`` (parts that are unknown are left out).
    """

    def __init__(self, message: str, file: str | Path | None = None, key: str | None = None) -> None:
        self.message = message
        self.file = str(file) if file is not None else None
        self.key = key
        super().__init__(str(self))

    def __str__(self) -> str:
        parts = [p for p in (self.file, self.key) if p]
        return ": ".join(parts + [" ".join(self.message.split())])


class Terminated(KeyboardInterrupt):
    """SIGTERM arrived: handled like Ctrl-C (outputs finished), reported with exit code 143."""
