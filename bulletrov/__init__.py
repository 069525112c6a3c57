"""bulletrov: ROV simulation on PyBullet with a Fossen hydrodynamic model and a reference engine.

The public names load on first use: ``import bulletrov`` (or a submodule, as the ``bulletrov`` command
does) loads no engine, no scenario model and no kernel, so a command can choose how the kernels run
before any exists (see :mod:`bulletrov._jit`).
"""

from __future__ import annotations

import importlib
import importlib.util

__version__ = "0.1.0"

#: public name -> the module that defines it
_LAZY = {
    "Scenario": "bulletrov.config",
    "load_scenario": "bulletrov.config",
    "load_scenario_dict": "bulletrov.config",
    "load_vehicle": "bulletrov.config",
    "BulletrovError": "bulletrov.errors",
    "ConfigError": "bulletrov.errors",
    "Simulation": "bulletrov.simulation",
    "Fleet": "bulletrov.fleet",
    "load": "bulletrov.runs",
    "build": "bulletrov.runs",
    "Observer": "bulletrov.observer",
}

__all__ = [*_LAZY, "__version__"]


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


def __getattr__(name: str) -> object:
    """A public name, imported from its module on first use; a submodule (``bulletrov.config``) too."""
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    if not name.startswith("_") and importlib.util.find_spec(f"bulletrov.{name}") is not None:
        return importlib.import_module(f"bulletrov.{name}")
    raise AttributeError(f"module 'bulletrov' has no attribute {name!r}")
