"""The numerical model of a vehicle (:class:`~bulletrov.vehicle.VehicleModel`) from its validated
vehicle file in an environment."""

from __future__ import annotations

import numpy as np

from bulletrov.config.scenario import EnvironmentConfig
from bulletrov.config.vehicle import VehicleConfig
from bulletrov.hydro import HydroParams, rigid_body_mass
from bulletrov.thrusters import ADVANCE_MODES, CURVE_POLYNOMIAL, CURVE_TABLE, THRUST_MODELS, ThrusterParams, unit_axes
from bulletrov.urdf_geometry import hull_extent
from bulletrov.vehicle import VehicleModel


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
