"""The built-in actuators by scenario ``type:`` name (plug-ins are named FILE.py:Class)."""

from __future__ import annotations

from bulletrov.actuators.base import Actuator
from bulletrov.actuators.tether import Tether

ACTUATOR_TYPES: dict[str, type[Actuator]] = {cls.type_name: cls for cls in (Tether,)}
