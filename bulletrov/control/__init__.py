"""Control system: a topic bus and swappable modules (planners, guidance, controllers, estimator, plug-ins)."""

from bulletrov.control.bus import Bus, Message
from bulletrov.control.module import Module, NavState

__all__ = ["Bus", "Message", "Module", "NavState"]
