"""Actuators besides the thrusters and the water (which are fused into each engine's compiled step):
a tether, a manipulator's reaction, a towed load. Registered in :data:`bulletrov.registry.ACTUATORS` or
a ``FILE.py:Class`` plug-in; both engines add its wrench to the external wrench before the added-mass
solve, and ``timeseries.csv``'s ``tau_*`` columns include it.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from pydantic import BaseModel


class Actuator:
    """A body wrench [N, N m], FRD at the CO, as a function of the vehicle's state.

    ``params`` are the scenario entry's keys besides ``type`` (validated by :attr:`Params` when given:
    then :attr:`settings`); ``model`` is the :class:`bulletrov.vehicle.VehicleModel` (mounts, mass).
    """

    type_name: ClassVar[str] = ""
    Params: ClassVar[type[BaseModel] | None] = None

    def __init__(self, params: dict[str, Any], model: Any, mounts: dict[str, Any] | None = None) -> None:
        self.params = params
        self.model = model
        self.mounts = mounts or {}
        self.settings: Any = self.Params.model_validate(params) if self.Params is not None else None

    def wrench(self, x_ned: np.ndarray, current_ned: np.ndarray) -> np.ndarray:
        """(6,) the wrench at NED/FRD 13-state ``x_ned`` with the current ``current_ned`` [m/s NED]."""
        raise NotImplementedError

