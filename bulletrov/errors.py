"""Typed errors. A :class:`ConfigError` becomes one line on stderr and exit code 2 in the CLI."""

from __future__ import annotations

from pathlib import Path
from typing import Any

#: longest excerpt of a value quoted in an error message [characters]
EXCERPT_CHARS = 60
#: longest message of a ConfigError [characters]; longer ones are cut (a backstop for quoted values)
MESSAGE_CHARS = 600


def excerpt(value: Any, limit: int = EXCERPT_CHARS, quote: bool = True) -> str:
    """A value for an error message: its ``repr`` (``str`` unless ``quote``) cut to ``limit`` characters."""
    text = repr(value) if quote else str(value)
    text = " ".join(text.split())
    return text if len(text) <= limit else text[:limit - 3] + "..."


class BulletrovError(Exception):
    """Base class of bulletrov's own errors."""

    config: bool = False  #: the error is bad input (exit 2) rather than a run that failed (exit 1)


class ConfigError(BulletrovError):
    """Bad input; ``str(err)`` is one line: ``FILE: KEY: MESSAGE`` (parts that are unknown left out)."""

    def __init__(self, message: str, file: str | Path | None = None, key: str | None = None) -> None:
        self.message = message
        self.file = str(file) if file is not None else None
        self.key = key
        super().__init__(str(self))

    def __str__(self) -> str:
        parts = [p for p in (self.file, self.key and excerpt(self.key, 2 * EXCERPT_CHARS, quote=False)) if p]
        return ": ".join(parts + [excerpt(self.message, MESSAGE_CHARS, quote=False)])


class Terminated(KeyboardInterrupt):
    """SIGTERM arrived: handled like Ctrl-C (outputs finished), reported with exit code 143."""
