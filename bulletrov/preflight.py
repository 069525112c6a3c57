"""Checks of a vehicle before its run starts, each a one-line :class:`~bulletrov.errors.ConfigError`
naming the key: a physics step the vehicle can take stably, a start above the seabed and clear of
the world's bodies."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from bulletrov.current import CurrentModel
from bulletrov.engines.base import Engine
from bulletrov.errors import ConfigError
from bulletrov.stability import STEP_MARGIN, is_stable, stable_step
from bulletrov.vehicle import VehicleModel
from bulletrov.world.seabed import Seabed


def check_step_is_stable(model: VehicleModel, cfg: Any, engine_name: str, dt: float, label: Path | str) -> None:
    """A ConfigError naming ``simulation.dt`` when ``dt`` [s] exceeds the stable step of the vehicle and the
    integrator (:mod:`bulletrov.stability`, with :data:`STEP_MARGIN` for what the linear model leaves out)."""
    integrator = cfg.simulation.integrator if engine_name == "reference" else "euler"
    current = CurrentModel.from_config(cfg.environment, 0).max_speed()
    hydro, thrusters, rho = model.hydro, model.thrusters, model.water_density
    if is_stable(hydro, thrusters, rho, dt / STEP_MARGIN, current, integrator):
        return
    limit = stable_step(hydro, thrusters, rho, current, integrator)
    raise ConfigError(f"{dt:g} s is beyond the stable step of vehicle {model.name} with the "
                      f"{integrator} integrator: at most {STEP_MARGIN * limit.dt:.3g} s ({STEP_MARGIN:.0%} of "
                      f"{limit.dt:.3g} s, where its {limit.dof} mode starts to grow)", label, "simulation.dt")


def check_start_above_seabed(model: VehicleModel, initial: Any, seabed: Seabed, label: Path | str,
                             tolerance: float = 0.01) -> None:
    """A ConfigError naming ``initial.position_ned`` when the hull starts inside the seabed (its lowest
    point, level, deeper than the bottom below the CO by more than ``tolerance`` [m])."""
    north, east, down = (float(v) for v in initial.position_ned)
    bottom = float(np.asarray(seabed.depth_at(north, east)))
    lowest = down + float(model.hydro.hull_bottom)
    if np.isfinite(bottom) and lowest > bottom + tolerance:
        raise ConfigError(f"the vehicle starts {lowest - bottom:.2f} m inside the seabed (the bottom is at "
                          f"{bottom:.2f} m there, the hull reaches {lowest:.2f} m)", label, "initial.position_ned")


def check_start_clear_of_bodies(engine: Engine, x0: np.ndarray, label: Path | str, tolerance: float = 0.01) -> None:
    """A ConfigError naming ``initial.position_ned`` when the hull, put at ``x0``, starts inside a world
    body (an obstacle, a rock, the pipeline, a vehicle listed before it) by more than ``tolerance`` [m];
    engines without collision geometry see none. The seabed has its own check above."""
    engine.reset(x0)
    inside = [(name, depth) for name, depth in engine.overlaps() if name != "seabed" and depth > tolerance]
    if inside:
        name, depth = inside[0]
        others = f" (and {len(inside) - 1} more)" if len(inside) > 1 else ""
        raise ConfigError(f"the vehicle starts {depth:.2f} m inside {name}{others}", label, "initial.position_ned")
