"""Built-in module types by name (the scenario's ``type:``); plug-ins are named FILE.py:Class."""

from __future__ import annotations

from bulletrov.control.ardusub import ArduSub, Pilot
from bulletrov.control.controllers import DpController, PathController
from bulletrov.control.estimators import Ekf
from bulletrov.control.formation import FollowController
from bulletrov.control.guidance import LosA, LosB
from bulletrov.control.module import Module
from bulletrov.control.planners import PathPlanner, WaypointPublisher

MODULE_TYPES: dict[str, type[Module]] = {
    cls.type_name: cls for cls in (PathPlanner, WaypointPublisher, LosA, LosB, DpController, PathController, Ekf,
                                  FollowController, Pilot, ArduSub)
}
