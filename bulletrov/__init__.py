"""bulletrov: ROV simulation on PyBullet with a Fossen hydrodynamic model and a reference engine."""

from bulletrov.config import Scenario, load_scenario, load_scenario_dict, load_vehicle
from bulletrov.errors import BulletrovError, ConfigError

__version__ = "0.1.0"

__all__ = ["Scenario", "Simulation", "Observer", "load_scenario", "load_scenario_dict", "load_vehicle",
           "BulletrovError", "ConfigError", "__version__"]


def __dir__() -> list[str]:
    return sorted(set(globals()) | {"Simulation", "Observer"})


def __getattr__(name: str) -> object:
    """``Simulation`` and ``Observer`` on first use (the engines load only when a simulation is made)."""
    if name == "Simulation":
        from bulletrov.simulation import Simulation

        return Simulation
    if name == "Observer":
        from bulletrov.observer import Observer

        return Observer
    raise AttributeError(f"module 'bulletrov' has no attribute {name!r}")
