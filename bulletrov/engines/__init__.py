"""Physics engines behind one interface (:class:`~bulletrov.engines.base.Engine`), selected by name from
:data:`bulletrov.registry.ENGINES` (loaded on first use)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from bulletrov.registry import ENGINES

if TYPE_CHECKING:
    from bulletrov.engines.base import Engine

__all__ = ["ENGINES", "create_engine", "engine_class"]


def engine_class(name: str) -> "type[Engine]":
    """The Engine subclass registered as ``name`` (KeyError for an unknown name)."""
    cls: type[Engine] = ENGINES[name]
    return cls


def create_engine(name: str, **kwargs: object) -> "Engine":
    """Instantiate a registered engine (``bullet`` or ``reference``)."""
    return engine_class(name)(**kwargs)
