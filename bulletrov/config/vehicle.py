"""The vehicle file (``vehicles/NAME.yaml``): typed, strict, physically checked."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from bulletrov.fields import Cubic, KeyProblem, Mat3, Mat6, Mat6xN, Number, ScalarOrVec, Strict, Vec3, VecN, \
    positive_definite
from bulletrov.sensors.config import MountConfig


class ThrustersConfig(Strict):
    """``thrusters:`` of a vehicle file. N thrusters = number of allocation columns."""

    diameter: ScalarOrVec = Field(description="propeller diameter(s) [m]")
    kt_forward: Cubic = Field(description="K_T(J) cubic for n > 0, highest power first")
    kt_reverse: Cubic = Field(description="K_T(J) cubic for n < 0, highest power first")
    advance_velocity: Literal["surge", "axial", "none"] = "surge"
    max_rpm: ScalarOrVec = Field(description="RPM saturation (one or per thruster)")
    allocation: Mat6xN = Field(description="6xN thrust allocation matrix T, tau = T f")
    loss_forward: VecN = Field(description="thrust-loss factor per thruster for n > 0")
    loss_reverse: VecN = Field(description="thrust-loss factor per thruster for n < 0")
    time_constant: ScalarOrVec = Field(0.0, description="first-order lag of the shaft speed behind the "
                                                        "command [s] (one or per thruster); 0: none, as the thesis")

    @property
    def count(self) -> int:
        return len(self.allocation[0])

    @model_validator(mode="after")
    def _check_sizes(self) -> "ThrustersConfig":
        n = self.count
        for key in ("loss_forward", "loss_reverse"):
            if len(getattr(self, key)) != n:
                raise KeyProblem(key, f"{len(getattr(self, key))} values for {n} thrusters (allocation has {n} columns)")
        for key in ("diameter", "max_rpm"):
            val = getattr(self, key)
            vals = val if isinstance(val, list) else [val]
            if isinstance(val, list) and len(val) != n:
                raise KeyProblem(key, f"{len(val)} values for {n} thrusters (allocation has {n} columns)")
            if any(v <= 0 for v in vals):
                raise KeyProblem(key, "must be positive")
        tc = self.time_constant if isinstance(self.time_constant, list) else [self.time_constant]
        if isinstance(self.time_constant, list) and len(tc) != n:
            raise KeyProblem("time_constant", f"{len(tc)} values for {n} thrusters (allocation has {n} columns)")
        if any(v < 0 for v in tc):
            raise KeyProblem("time_constant", "must not be negative")
        return self

    def per_thruster(self, key: str) -> np.ndarray:
        """A scalar-or-list key as an (N,) array."""
        val = getattr(self, key)
        return np.array(val if isinstance(val, list) else [val] * self.count, dtype=float)


class VehicleConfig(Strict):
    """A vehicle file (SI units, body FRD at the CO)."""

    name: str
    base: str | None = None
    urdf: str = Field(description="URDF file (geometry; its inertial is generated from this file)")
    mass: Number
    inertia_co: Mat3 = Field(description="inertia about the CO [kg m^2], body FRD")
    cog: Vec3
    cob: Vec3
    buoyancy: Number | None = None
    volume: Number | None = None
    added_mass: Mat6
    linear_damping: Mat6
    quadratic_damping: Mat6
    thrusters: ThrustersConfig
    mounts: dict[str, MountConfig] = Field(default_factory=dict,
                                           description="named sensor mounts (position FRD [m], euler_deg)")

    @model_validator(mode="after")
    def _check_physics(self) -> "VehicleConfig":
        if self.mass <= 0:
            raise KeyProblem("mass", f"must be positive, got {self.mass}")
        if (self.buoyancy is None) == (self.volume is None):
            raise KeyProblem("buoyancy", "give exactly one of 'buoyancy' (N) or 'volume' (m^3)")
        for key in ("buoyancy", "volume"):
            v = getattr(self, key)
            if v is not None and v < 0:
                raise KeyProblem(key, f"must not be negative, got {v}")
        i_co = np.array(self.inertia_co)
        if not np.allclose(i_co, i_co.T, atol=1e-9 * max(1.0, np.abs(i_co).max())):
            raise KeyProblem("inertia_co", "must be symmetric")
        r = np.array(self.cog)
        i_cg = i_co - self.mass * (np.dot(r, r) * np.eye(3) - np.outer(r, r))
        if not positive_definite(i_cg):
            raise KeyProblem("inertia_co", "is not a physical inertia: the inertia about the COG "
                            "(parallel-axis theorem with mass and cog) is not positive definite")
        m_a = np.array(self.added_mass)
        if not np.allclose(m_a, m_a.T, atol=1e-9 * max(1.0, np.abs(m_a).max())):
            raise KeyProblem("added_mass", "must be symmetric")
        from bulletrov.hydro import rigid_body_mass

        if not positive_definite(rigid_body_mass(self.mass, r, i_co) + m_a):
            raise KeyProblem("added_mass", "M_RB + M_A is not positive definite")
        return self
