"""Physics engines behind one interface, selected by name from a registry."""

from __future__ import annotations

from typing import Callable

from bulletrov.engines.base import Engine

ENGINES: dict[str, Callable[..., Engine]] = {}


def register(name: str) -> Callable[[type], type]:
    """Class decorator adding an engine to :data:`ENGINES`."""

    def deco(cls: type) -> type:
        ENGINES[name] = cls
        return cls

    return deco


def create_engine(name: str, **kwargs: object) -> Engine:
    """Instantiate a registered engine (``bullet`` or ``reference``)."""
    # import for registration side effects
    from bulletrov.engines import bullet, reference  # noqa: F401

    return ENGINES[name](**kwargs)
