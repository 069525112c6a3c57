"""The numerical model of a vehicle in an environment (:class:`VehicleModel`; built from the validated
files by :func:`bulletrov.config.model.build_vehicle_model`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from bulletrov.hydro import HydroParams, inertia_about_cog
from bulletrov.thrusters import MODEL_KT, ThrusterParams


@dataclass(frozen=True)
class VehicleModel:
    """Everything the engines and actuators need of one vehicle, as arrays (SI, FRD at the CO)."""

    name: str
    urdf: str
    hydro: HydroParams
    thrusters: ThrusterParams
    water_density: float  #: rho [kg/m^3]
    gravity: float  #: g [m/s^2]
    #: (N,) first-order lag of each shaft speed behind its command [s]; 0: none
    thruster_time_constant: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #: (numerator, denominator) of the thrust dynamics K(s) of the ``command`` model; None: none
    thruster_dynamics: tuple[np.ndarray, np.ndarray] | None = None

    @property
    def command_name(self) -> str:
        """What the thrusters are commanded in, as the columns name it: ``rpm`` (K_T model) or
        ``command`` (normalised command model)."""
        return "rpm" if self.thrusters.model == MODEL_KT else "command"

    @property
    def n_thrusters(self) -> int:
        return int(self.thrusters.allocation.shape[1])

    @property
    def inertia_cog(self) -> np.ndarray:
        """(3, 3) inertia about the COG, body FRD [kg m^2]."""
        return inertia_about_cog(self.hydro.mass, self.hydro.r_g, self.hydro.inertia_co)
