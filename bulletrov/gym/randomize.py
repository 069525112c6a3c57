"""Domain randomisation of the batched vector environments: the scenario's ``randomize:``
(:mod:`bulletrov.config.randomize`) drawn for one sub-environment at each of its resets.

The draws come from a stream of the sub-environment's episode seed alone
(``numpy.random.default_rng([seed, crc32("randomize")])``), in the order of
:data:`bulletrov.config.randomize.PARAMETERS`, so the same seed gives the same vehicle. What a draw
changes (the vehicle file's values are the nominal ones):

- ``mass``: m + dm, the weight (m + dm) g with it; M_RB from the new mass and CG, the inertia about the
  CO kept; ``cog_offset``: r_g + d (the restoring moment and M_RB follow);
- ``buoyancy``: B + dB; ``added_mass_scale``: s M_A; ``damping_scale``: s D_L and s D_q;
- ``thruster_gain``: each thruster's thrust times g_i; ``loss_forward`` / ``loss_reverse``: each
  thruster's thrust-loss factor theta times f_i;
- ``current_ned``: the scenario's current plus d [m/s NED], constant over the episode.

M^-1 = (M_RB + M_A)^-1 is recomputed per draw.
"""

from __future__ import annotations

import zlib
from typing import Any

import numpy as np

from bulletrov.config.randomize import Draw, RandomizeConfig
from bulletrov.engines.batched import BatchedEngine
from bulletrov.hydro import rigid_body_mass
from bulletrov.vehicle import VehicleModel

_STREAM = zlib.crc32(b"randomize")


def draw_values(draws: list[Draw], rng: np.random.Generator) -> np.ndarray:
    """One value per component (fixed, uniform or normal), in order."""
    out = np.empty(len(draws))
    for j, d in enumerate(draws):
        if d.kind == "fixed":
            out[j] = d.a
        elif d.kind == "uniform":
            out[j] = rng.uniform(d.a, d.b)
        else:
            out[j] = rng.normal(d.a, d.b)
    return out


class Randomizer:
    """The laws of a scenario's ``randomize:`` for ``model``; :meth:`apply` draws a vehicle."""

    def __init__(self, spec: RandomizeConfig, model: VehicleModel, current_ned: np.ndarray, label: str = "") -> None:
        try:
            self.laws = spec.draws(model.n_thrusters)
        except ValueError as e:
            raise ValueError(f"{label}: {e}") from None
        self.names = list(self.laws)  #: the parameters drawn, in order
        self.model = model
        self.current_ned = np.asarray(current_ned, dtype=float)

    def draw(self, seed: int) -> dict[str, np.ndarray]:
        """The values of episode seed ``seed`` ({name: (components,)})."""
        rng = np.random.default_rng([int(seed), _STREAM])
        return {name: draw_values(laws, rng) for name, laws in self.laws.items()}

    def apply(self, engine: BatchedEngine, i: int, seed: int) -> dict[str, Any]:
        """Draw vehicle ``i`` of ``engine`` for episode seed ``seed``; returns the drawn values (scalars
        for one-component parameters)."""
        v = self.draw(seed)
        h = self.model.hydro
        g = self.model.gravity
        mass = h.mass + float(v["mass"][0]) if "mass" in v else h.mass
        r_g = h.r_g + v["cog_offset"] if "cog_offset" in v else h.r_g
        m_a = h.m_a * float(v["added_mass_scale"][0]) if "added_mass_scale" in v else h.m_a
        ds = float(v["damping_scale"][0]) if "damping_scale" in v else None
        changed = any(k in v for k in ("mass", "cog_offset", "added_mass_scale", "damping_scale", "buoyancy"))
        if changed:
            m_rb = rigid_body_mass(mass, r_g, h.inertia_co) if ("mass" in v or "cog_offset" in v) else h.m_rb
            hydro = h._replace(
                mass=mass, r_g=np.asarray(r_g, dtype=float), m_rb=m_rb, m_a=m_a, m_inv=np.linalg.inv(m_rb + m_a),
                d_lin=h.d_lin * ds if ds is not None else h.d_lin, d_quad=h.d_quad * ds if ds is not None else h.d_quad,
                weight=mass * g if "mass" in v else h.weight,
                buoyancy=h.buoyancy + float(v["buoyancy"][0]) if "buoyancy" in v else h.buoyancy)
        else:
            hydro = h
        tp = self.model.thrusters
        engine.set_vehicle(i, hydro,
                           tp.loss_forward * v["loss_forward"] if "loss_forward" in v else None,
                           tp.loss_reverse * v["loss_reverse"] if "loss_reverse" in v else None,
                           v.get("thruster_gain"))
        engine.current[i] = self.current_ned + v["current_ned"] if "current_ned" in v else self.current_ned
        return {name: (float(val[0]) if len(val) == 1 else val) for name, val in v.items()}
