"""The numerical model of a vehicle in an environment, built from the validated files."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from bulletrov.config import EnvironmentConfig, VehicleConfig
from bulletrov.hydro import HydroParams, inertia_about_cog, rigid_body_mass
from bulletrov.thrusters import ADVANCE_MODES, CURVE_POLYNOMIAL, CURVE_TABLE, MODEL_KT, THRUST_MODELS, ThrusterParams, \
    unit_axes
from bulletrov.urdf_geometry import hull_extent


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


def build_vehicle_model(vehicle: VehicleConfig, env: EnvironmentConfig) -> VehicleModel:
    """Arrays of the vehicle file in the given environment (buoyancy from volume uses rho g V)."""
    mass = float(vehicle.mass)
    r_g = np.array(vehicle.cog, dtype=float)
    r_b = np.array(vehicle.cob, dtype=float)
    inertia_co = np.array(vehicle.inertia_co, dtype=float)
    m_rb = rigid_body_mass(mass, r_g, inertia_co)
    m_a = np.array(vehicle.added_mass, dtype=float)
    weight = mass * env.gravity
    if vehicle.buoyancy is not None:
        buoyancy = float(vehicle.buoyancy)
    else:
        buoyancy = env.water_density * env.gravity * float(vehicle.volume or 0.0)
    bottom, height = hull_extent(vehicle.urdf)  # the free surface: buoyancy by the submerged share
    hydro = HydroParams(
        mass=mass, r_g=r_g, r_b=r_b, inertia_co=inertia_co, m_rb=m_rb, m_a=m_a,
        m_inv=np.linalg.inv(m_rb + m_a),
        d_lin=np.array(vehicle.linear_damping, dtype=float),
        d_quad=np.array(vehicle.quadratic_damping, dtype=float),
        weight=float(weight), buoyancy=buoyancy, hull_bottom=bottom, hull_height=height,
    )
    t = vehicle.thrusters
    allocation = t.allocation_matrix()
    model = THRUST_MODELS[t.model]
    curve_kind, curve, dynamics = CURVE_POLYNOMIAL, np.zeros(0), None
    command_limit = t.per_thruster("max_rpm")
    if t.model == "command" and t.command is not None:
        c = t.command
        if c.polynomial is not None:
            curve = np.array(c.polynomial, dtype=float)
        else:
            assert c.table is not None
            curve_kind = CURVE_TABLE
            curve = np.concatenate([c.table.normalised(), c.table.thrust]).astype(float)
        command_limit = np.full(t.count, float(c.limit))
        if c.dynamics is not None:
            dynamics = (np.array(c.dynamics.numerator, dtype=float), np.array(c.dynamics.denominator, dtype=float))
    thrusters = ThrusterParams(
        diameter=t.per_thruster("diameter"),
        kt_forward=np.array(t.kt_forward or [0.0] * 4, dtype=float),
        kt_reverse=np.array(t.kt_reverse or [0.0] * 4, dtype=float),
        loss_forward=t.per_thruster("loss_forward"),
        loss_reverse=t.per_thruster("loss_reverse"),
        allocation=allocation,
        axis=unit_axes(allocation),
        advance=ADVANCE_MODES[t.advance_velocity],
        max_rpm=t.per_thruster("max_rpm"),
        model=model,
        curve_kind=curve_kind,
        curve=curve,
        command_limit=command_limit,
    )
    return VehicleModel(vehicle.name, vehicle.urdf, hydro, thrusters,
                        float(env.water_density), float(env.gravity), t.per_thruster("time_constant"), dynamics)
