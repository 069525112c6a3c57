"""FluidForces: the water's forces on the vehicle for an engine that integrates the rigid body itself.

The engine (Bullet) integrates M_RB nu_dot + C_RB(nu) nu = tau_applied. Added mass cannot live in its
scalar mass and a lagged ``-M_A nu_dot_prev`` diverges once M_A exceeds M_RB, so each step solves the
full model (thesis eq. 4.9) for the acceleration

    nu_dot* = (M_RB + M_A)^-1 (tau - C_RB(nu) nu - C_A(nu_r) nu_r - D(nu_r) nu_r - g(eta))

and applies ``tau_applied = tau - C_A(nu_r) nu_r - D(nu_r) nu_r - g(eta) - M_A nu_dot*``; the rigid
body then accelerates exactly as the full model says. C_RB is not applied (the engine has it); C_A
(Munk moment included) and damping use the water-relative velocity nu_r = nu - nu_c. Weight and buoyancy
act together from the first step.

In contact, the contact wrench of the previous step joins the solve (it accelerates the added mass as
well as the body), so a vehicle resting on the seabed presses on it with its full net weight.
"""

from __future__ import annotations

import numpy as np

from bulletrov._jit import kernel
from bulletrov.frames import quat_to_rotation
from bulletrov.hydro import coriolis_rigid_body_force, current_body, fluid_force, pack_hydro, \
    unpack_hydro
from bulletrov.smallmat import matvec
from bulletrov.vehicle import VehicleModel


@kernel
def applied_wrench(hbuf: np.ndarray, x_ned: np.ndarray, tau_ext: np.ndarray, current_ned: np.ndarray,
                   tau_contact: np.ndarray) -> np.ndarray:
    """Body wrench (FRD at the CO) to apply to a rigid body of mass M_RB: see the module docstring.

    ``hbuf`` is :func:`bulletrov.hydro.pack_hydro` of the vehicle's HydroParams. ``tau_contact`` is the
    contact wrench of the previous step (FRD at the CO; zeros in open water): contact forces accelerate
    the added mass too, so they enter the solve for nu_dot*, but are not applied (the engine has them).
    """
    p = unpack_hydro(hbuf)
    r = quat_to_rotation(x_ned[3:7])
    nu = x_ned[7:13].copy()
    nu_r = nu - current_body(r, current_ned)
    f_water = fluid_force(p, r, nu_r, x_ned[2])
    nu_dot = matvec(p.m_inv, tau_ext + tau_contact + f_water
                    - coriolis_rigid_body_force(p.mass, p.r_g, p.inertia_co, nu))
    return tau_ext + f_water - matvec(p.m_a, nu_dot)


class FluidForces:
    """Added mass (exact scheme), added-mass Coriolis, damping, restoring forces and current."""

    def __init__(self, model: VehicleModel, current_ned: np.ndarray) -> None:
        self.params = pack_hydro(model.hydro)
        self.current_ned = np.asarray(current_ned, dtype=float)

    def wrench(self, x_ned: np.ndarray, tau_ext: np.ndarray, tau_contact: np.ndarray | None = None) -> np.ndarray:
        """Total body wrench to apply (``tau_ext`` plus the water's part), FRD at the CO."""
        return applied_wrench(self.params, np.asarray(x_ned, dtype=float), np.asarray(tau_ext, dtype=float),
                              self.current_ned, np.zeros(6) if tau_contact is None else tau_contact)
