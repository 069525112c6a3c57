"""The vehicle file (``vehicles/NAME.yaml``): typed, strict, physically checked."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from bulletrov.fields import KeyProblem, Mat3, Mat6, Mat6xN, NonNegative, NonNegativeScalarOrVec, Positive, \
    PositiveScalarOrVec, Strict, Vec3, Vec4, VecN, positive_definite
from bulletrov.config.ardusub import ArduSubConfig
from bulletrov.sensors.config import MountConfig


class CommandTable(Strict):
    """``thrusters.command.table``: steady thrust [N] at commands, normalised (``command``) or ArduSub PWM
    microseconds (``pwm_us``, c = (PWM - 1500) / 400); linear between points, held beyond the ends."""

    command: VecN | None = None
    pwm_us: VecN | None = None
    thrust: VecN

    @model_validator(mode="after")
    def _check(self) -> "CommandTable":
        if (self.command is None) == (self.pwm_us is None):
            raise KeyProblem("command", "give exactly one of 'command' (normalised) or 'pwm_us'")
        key = "command" if self.command is not None else "pwm_us"
        xs = getattr(self, key)
        if len(xs) < 2 or len(xs) != len(self.thrust):
            raise KeyProblem("thrust", f"{len(self.thrust)} thrust values for {len(xs)} {key} values (need >= 2, "
                                       "one per point)")
        if any(b <= a for a, b in zip(xs, xs[1:])):
            raise KeyProblem(key, "must be strictly increasing")
        return self

    def normalised(self) -> list[float]:
        """The table's commands, normalised."""
        from bulletrov.thrusters import pwm_to_command

        return self.command if self.command is not None else [float(c) for c in pwm_to_command(self.pwm_us)]


class TransferFunction(Strict):
    """K(s) = numerator(s) / denominator(s), coefficients highest power of s first."""

    numerator: VecN
    denominator: VecN

    @model_validator(mode="after")
    def _check(self) -> "TransferFunction":
        num, den = np.array(self.numerator), np.array(self.denominator)
        if len(den) == 0 or den[0] == 0.0:
            raise KeyProblem("denominator", "leading coefficient must not be zero")
        if len(num) == 0 or len(num) > len(den):
            raise KeyProblem("numerator", "K(s) must be proper (numerator degree <= denominator degree)")
        if len(den) > 1 and np.any(np.roots(den).real >= 0.0):
            raise KeyProblem("denominator", f"K(s) is not stable: poles {np.round(np.roots(den), 6).tolist()}")
        if den[-1] == 0.0 or not np.isclose(num[-1] / den[-1], 1.0, rtol=1e-9, atol=0.0):
            raise KeyProblem("numerator", "K(s) must have unit DC gain (numerator[-1] = denominator[-1]): "
                                          "the curve is the steady thrust")
        return self


class CommandModelConfig(Strict):
    """``thrusters.command``: the ``command`` thrust model (normalised command c in [-1, 1])."""

    polynomial: VecN | None = Field(None, description="steady thrust F(c) [N], highest power of c first")
    table: CommandTable | None = None
    limit: Positive = Field(1.0, description="command saturation |c| (normalised)")
    dynamics: TransferFunction | None = Field(None, description="thrust / steady thrust; none: instantaneous")

    @model_validator(mode="after")
    def _check(self) -> "CommandModelConfig":
        if (self.polynomial is None) == (self.table is None):
            raise KeyProblem("polynomial", "give exactly one of 'polynomial' or 'table'")
        if self.polynomial is not None and not self.polynomial:
            raise KeyProblem("polynomial", "needs at least one coefficient")
        cs = np.linspace(-self.limit, self.limit, 2001)
        f = np.array([self.steady_thrust(float(c)) for c in cs])
        key = "polynomial" if self.polynomial is not None else "table"
        if abs(self.steady_thrust(0.0)) > 1e-9:
            raise KeyProblem(key, f"thrust at zero command must be 0, got {self.steady_thrust(0.0):g} N")
        wrong = cs * f < 0.0
        if wrong.any():
            raise KeyProblem(key, f"thrust must have the command's sign (wrong at c = {cs[wrong][0]:.3g})")
        return self

    def steady_thrust(self, c: float) -> float:
        """F(c) [N] (pure Python, for checks)."""
        if self.polynomial is not None:
            return float(np.polyval(self.polynomial, c))
        assert self.table is not None
        return float(np.interp(c, self.table.normalised(), self.table.thrust))


#: keys of the ``kt`` model that a vehicle with ``model: kt`` must give
KT_KEYS = ("diameter", "kt_forward", "kt_reverse", "max_rpm")


class ThrustersConfig(Strict):
    """``thrusters:`` of a vehicle file. N thrusters: allocation columns, or positions/directions rows.

    ``model: kt`` (default) takes RPM commands through K_T(J) (``diameter``, ``kt_*``, ``max_rpm``,
    ``advance_velocity``, ``time_constant``); ``model: command`` takes normalised commands through the
    ``command:`` curve and dynamics (the K_T keys may stay, e.g. from a ``base`` vehicle, and are unused).
    """

    model: Literal["kt", "command"] = "kt"
    diameter: PositiveScalarOrVec | None = Field(None, description="propeller diameter(s) [m]")
    kt_forward: Vec4 | None = Field(None, description="K_T(J) cubic for n > 0, highest power first")
    kt_reverse: Vec4 | None = Field(None, description="K_T(J) cubic for n < 0, highest power first")
    advance_velocity: Literal["surge", "axial", "none"] = "surge"
    max_rpm: PositiveScalarOrVec | None = Field(None, description="RPM saturation (one or per thruster)")
    allocation: Mat6xN | None = Field(None, description="6xN thrust allocation matrix T, tau = T f")
    positions: list[Vec3] | None = Field(None, description="thruster positions, body FRD at the CO [m] (N rows)")
    directions: list[Vec3] | None = Field(None, description="thrust directions, body FRD (N rows, normalised)")
    loss_forward: VecN | None = Field(None, description="thrust-loss factor per thruster for n > 0 (default 1)")
    loss_reverse: VecN | None = Field(None, description="thrust-loss factor per thruster for n < 0 (default 1)")
    time_constant: NonNegativeScalarOrVec = Field(0.0, description="first-order lag of the shaft speed behind "
                                                  "the command [s] (one or per thruster); 0: none, as the thesis")
    command: CommandModelConfig | None = Field(None, description="the command model (with model: command)")

    @property
    def count(self) -> int:
        if self.allocation is not None:
            return len(self.allocation[0])
        return len(self.positions or [])

    @model_validator(mode="after")
    def _check_sizes(self) -> "ThrustersConfig":
        if self.allocation is not None and (self.positions is not None or self.directions is not None):
            raise KeyProblem("allocation", "give either 'allocation' or 'positions' and 'directions', not both")
        if self.allocation is None:
            if self.positions is None or self.directions is None:
                missing = "positions" if self.positions is None else "directions"
                raise KeyProblem(missing, "missing: give 'allocation' (6xN) or 'positions' and 'directions' (N x 3)")
            if len(self.positions) != len(self.directions) or not self.positions:
                raise KeyProblem("directions", f"{len(self.directions)} directions for {len(self.positions)} positions")
            for i, d in enumerate(self.directions):
                if np.linalg.norm(d) < 1e-9:
                    raise KeyProblem("directions", f"row {i} is a zero vector")
        n = self.count
        if self.model == "kt":
            for key in KT_KEYS:
                if getattr(self, key) is None:
                    raise KeyProblem(key, "missing required key (thruster model 'kt')")
        elif self.command is None:
            raise KeyProblem("command", "missing required key (thruster model 'command')")
        for key in ("loss_forward", "loss_reverse", "diameter", "max_rpm", "time_constant"):
            val = getattr(self, key)
            if isinstance(val, list) and len(val) != n:
                raise KeyProblem(key, f"{len(val)} values for {n} thrusters")
        return self

    def per_thruster(self, key: str) -> np.ndarray:
        """A scalar-or-list key as an (N,) array (a missing loss factor: 1; other missing keys: 0)."""
        val = getattr(self, key)
        if val is None:
            val = 1.0 if key.startswith("loss_") else 0.0
        return np.array(val if isinstance(val, list) else [val] * self.count, dtype=float)

    def allocation_matrix(self) -> np.ndarray:
        """(6, N) T: as given, or the columns [d; r x d] of the geometry."""
        if self.allocation is not None:
            return np.array(self.allocation, dtype=float)
        from bulletrov.thrusters import geometry_allocation

        return geometry_allocation(np.array(self.positions), np.array(self.directions))


#: relative slack of the triangle inequality of the principal moments (a flat plate meets it exactly)
TRIANGLE_TOLERANCE = 1e-6


class VehicleConfig(Strict):
    """A vehicle file (SI units, body FRD at the CO)."""

    name: str
    base: str | None = None
    urdf: str = Field(description="URDF file (geometry; its inertial is generated from this file)")
    mass: Positive
    inertia_co: Mat3 = Field(description="inertia about the CO [kg m^2], body FRD")
    cog: Vec3
    cob: Vec3
    buoyancy: NonNegative | None = None
    volume: NonNegative | None = None
    added_mass: Mat6
    linear_damping: Mat6
    quadratic_damping: Mat6
    thrusters: ThrustersConfig
    mounts: dict[str, MountConfig] = Field(default_factory=dict,
                                           description="named sensor mounts (position FRD [m], euler_deg)")
    ardusub: ArduSubConfig | None = Field(None, description="ArduSub SITL's servo outputs to the thrusters "
                                                            "(bulletrov sitl, docs/ardusub.md)")

    @model_validator(mode="after")
    def _check_physics(self) -> "VehicleConfig":
        if (self.buoyancy is None) == (self.volume is None):
            raise KeyProblem("buoyancy", "give exactly one of 'buoyancy' (N) or 'volume' (m^3)")
        i_co = np.array(self.inertia_co)
        if not np.allclose(i_co, i_co.T, atol=1e-9 * max(1.0, np.abs(i_co).max())):
            raise KeyProblem("inertia_co", "must be symmetric")
        r = np.array(self.cog)
        i_cg = i_co - self.mass * (np.dot(r, r) * np.eye(3) - np.outer(r, r))
        if not positive_definite(i_cg):
            raise KeyProblem("inertia_co", "is not a physical inertia: the inertia about the COG "
                            "(parallel-axis theorem with mass and cog) is not positive definite")
        moments = np.linalg.eigvalsh(0.5 * (i_cg + i_cg.T))  # ascending
        if moments[2] > (moments[0] + moments[1]) * (1 + TRIANGLE_TOLERANCE):
            raise KeyProblem("inertia_co", "is not a physical inertia: the principal moments about the COG "
                             f"({', '.join(f'{m:.4g}' for m in moments)} kg m^2) break the triangle inequality "
                             f"(the largest, {moments[2]:.4g}, exceeds the sum of the other two, "
                             f"{moments[0] + moments[1]:.4g})")
        m_a = np.array(self.added_mass)
        if not np.allclose(m_a, m_a.T, atol=1e-9 * max(1.0, np.abs(m_a).max())):
            raise KeyProblem("added_mass", "must be symmetric")
        from bulletrov.hydro import rigid_body_mass

        if not positive_definite(rigid_body_mass(self.mass, r, i_co) + m_a):
            raise KeyProblem("added_mass", "M_RB + M_A is not positive definite")
        if self.ardusub is not None:
            n = self.thrusters.count
            beyond = [s.thruster for s in self.ardusub.servos if s.thruster > n]
            if beyond:
                raise KeyProblem("ardusub", f"servos drive thruster {beyond[0]}, but the vehicle has {n} thrusters")
        return self
