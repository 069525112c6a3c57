"""A scenario of one vehicle or several as the run it describes, the one entry point of the drivers:
``load("demo")`` is a :class:`~bulletrov.simulation.Simulation`, ``load("two_rovs_collide")`` a
:class:`~bulletrov.fleet.Fleet`, both a :class:`~bulletrov.world_run.WorldRun` (the one loop).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from bulletrov.config import FleetScenario, Scenario, load_any
from bulletrov.fleet import Fleet
from bulletrov.observer import Observer
from bulletrov.simulation import Simulation, _folder_first, _override_list

__all__ = ["build", "load"]


def build(scenario: Scenario | FleetScenario, engine: str | None = None, gui: bool = False,
          output_dir: Path | None = None, observers: Iterable[Observer] = (),
          vehicle_observers: Mapping[str, Iterable[Observer]] | None = None, keep: bool = True,
          ) -> Simulation | Fleet:
    """The run of a loaded scenario (a :class:`Simulation` or a :class:`Fleet`), its and each vehicle's observers."""
    per_vehicle = {name: list(obs) for name, obs in (vehicle_observers or {}).items()}
    if isinstance(scenario, FleetScenario):
        return Fleet(scenario, engine=engine, gui=gui, output_dir=output_dir, observers=observers,
                     vehicle_observers=per_vehicle, keep=keep)
    run_observers = list(observers)
    if run_observers:
        raise TypeError("observers of a run of one vehicle are that vehicle's: give them as vehicle_observers")
    unknown = set(per_vehicle) - {scenario.vehicle.name}
    if unknown:
        raise KeyError(f"no vehicle named {sorted(unknown)[0]!r} (vehicles: {scenario.vehicle.name})")
    return Simulation(scenario, engine=engine, gui=gui, output_dir=output_dir,
                      observers=per_vehicle.get(scenario.vehicle.name, ()), keep=keep)


def load(path: str | Path, overrides: Mapping[str, Any] | Sequence[str] | None = None,
         out: str | Path | None = None, engine: str | None = None, plots: bool = True, overwrite: bool = False,
         **kwargs: Any) -> Simulation | Fleet:
    """Load a scenario with overrides as its run (:func:`build`), as :meth:`Simulation.from_file` does."""
    scenario = load_any(path, _override_list(overrides))
    observers, per_vehicle = _folder_first(scenario, out, plots, overwrite, kwargs.pop("observers", ()),
                                           kwargs.pop("vehicle_observers", {}))
    return build(scenario, engine=engine, output_dir=Path(out) if out is not None else None, observers=observers,
                 vehicle_observers=per_vehicle, **kwargs)
