"""Physics engines behind one interface (:class:`~bulletrov.engines.base.Engine`), selected by name.

A new engine is one module with an :class:`Engine` subclass and one line in :data:`ENGINES`; the
scenario's ``engine:`` key and ``--engine`` take their choices from there. Modules load on first use.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from bulletrov.engines.base import Engine

#: engine name -> "module:Class"
ENGINES: dict[str, str] = {
    "bullet": "bulletrov.engines.bullet:BulletEngine",
    "reference": "bulletrov.engines.reference:ReferenceEngine",
}


def engine_class(name: str) -> "type[Engine]":
    """The Engine subclass registered as ``name`` (KeyError for an unknown name)."""
    module, cls = ENGINES[name].split(":")
    return getattr(importlib.import_module(module), cls)


def create_engine(name: str, **kwargs: object) -> "Engine":
    """Instantiate a registered engine (``bullet`` or ``reference``)."""
    return engine_class(name)(**kwargs)
