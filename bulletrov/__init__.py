"""bulletrov: ROV simulation on PyBullet with a Fossen hydrodynamic model and a reference engine."""

from bulletrov.config import Scenario, load_scenario, load_scenario_dict, load_vehicle
from bulletrov.errors import BulletrovError, ConfigError

__version__ = "0.1.0"

__all__ = ["Scenario", "load_scenario", "load_scenario_dict", "load_vehicle", "BulletrovError", "ConfigError",
           "__version__"]
