"""Several vehicles in one world: a :class:`Fleet` steps them together (the loop of
:mod:`bulletrov.world_run`).

Each vehicle is a :class:`~bulletrov.vehicle_run.VehicleRun` with its engine on the fleet's world, where
the vehicles collide and see each other. The bus is shared and namespaced per vehicle, as ROS names are
(``rov1/nav/truth``; another vehicle's topic by its absolute name, ``/rov1/nav/truth``). The first
vehicle's random streams come from the scenario's seed (a fleet of one is the single-vehicle run, byte
for byte), the others' from the seed and their place in the list.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from bulletrov.config import FleetScenario, load_any
from bulletrov.control.module import NavState
from bulletrov.errors import ConfigError
from bulletrov.observer import Observer
from bulletrov.result import RunResult
from bulletrov.simulation import _folder_first, _override_list
from bulletrov.vehicle_run import VehicleRun, vehicle_seed
from bulletrov.world_run import FleetContact, WorldRun

__all__ = ["Fleet", "FleetContact", "vehicle_seed"]


class Fleet(WorldRun):
    """Several vehicles in one world (a scenario with ``vehicles:``), stepped from outside or run to the end.

    The step API of :class:`~bulletrov.simulation.Simulation` for all of them (:meth:`step`, :meth:`run`,
    :meth:`reset`, :meth:`close`, :attr:`t`, :meth:`publish` on absolute topics) and, per vehicle by name,
    ``fleet["rov1"]`` (:class:`~bulletrov.vehicle_run.VehicleRun`: ``state``, ``set_rpm``, ``set_wrench``,
    ``publish``, ``attach``, ``result``).

    Parameters
    ----------
    scenario
        A loaded scenario of several vehicles (:func:`bulletrov.config.load_any`), or see :meth:`from_file`.
    engine, gui, keep, output_dir
        As for :class:`~bulletrov.simulation.Simulation` (the folder: ``DIR/NAME/`` per vehicle).
    observers, vehicle_observers
        Observers of the fleet (they hear :data:`bulletrov.world_run.WORLD_HOOKS`) and per vehicle name.
    """

    def __init__(self, scenario: FleetScenario, engine: str | None = None, gui: bool = False,
                 output_dir: Path | None = None, observers: Iterable[Observer] = (),
                 vehicle_observers: Mapping[str, Iterable[Observer]] | None = None, keep: bool = True) -> None:
        self.scenario = scenario
        super().__init__(scenario.label, scenario.config, scenario.world, scenario.members, several=True,
                         engine=engine, gui=gui, output_dir=output_dir, observers=observers,
                         vehicle_observers=vehicle_observers, keep=keep)

    @classmethod
    def from_file(cls, path: str | Path, overrides: Mapping[str, Any] | Sequence[str] | None = None,
                  out: str | Path | None = None, engine: str | None = None, plots: bool = True,
                  **kwargs: Any) -> "Fleet":
        """Load a scenario of several vehicles with overrides, as :meth:`Simulation.from_file` does one."""
        scenario = load_any(path, _override_list(overrides))
        if not isinstance(scenario, FleetScenario):
            raise ConfigError("lists one vehicle (no 'vehicles:'): use bulletrov.Simulation", scenario.label)
        observers, vehicle_observers = _folder_first(scenario, out, plots, False, kwargs.pop("observers", ()),
                                                     kwargs.pop("vehicle_observers", {}))
        return cls(scenario, engine=engine, output_dir=Path(out) if out is not None else None, observers=observers,
                   vehicle_observers=vehicle_observers, **kwargs)

    # -- vehicles -----------------------------------------------------------------------------------
    def __getitem__(self, name: str) -> VehicleRun:
        """The vehicle ``name`` (KeyError naming the vehicles there are)."""
        try:
            return self.vehicles[name]
        except KeyError:
            raise KeyError(f"no vehicle named {name!r} (vehicles: {', '.join(self.vehicles)})") from None

    # -- the step API -------------------------------------------------------------------------------
    def states(self) -> dict[str, NavState]:
        """The true state of every vehicle, by name."""
        return {name: v.state for name, v in self.vehicles.items()}

    def publish(self, topic: str, value: Any) -> None:
        """Put a message on the shared bus (a vehicle's topic by its full name: ``rov1/setpoint``)."""
        self.bus.publish(topic.lstrip("/"), value, self.t, "api")

    def run(self, realtime: bool = False) -> dict[str, RunResult]:
        """The rest of the scenario, then the end of the run; each vehicle's result by name."""
        self._run_to_end(realtime)
        return self.results()

    def results(self) -> dict[str, RunResult]:
        """Each vehicle's run in memory, by name (ends the run if it has not ended)."""
        if self._ended is None:
            self.close_run()
        return {name: v.result() for name, v in self.vehicles.items()}

    def reset(self, seed: int | None = None) -> dict[str, NavState]:
        """Every vehicle back to its initial state (see :meth:`Simulation.reset`); returns :meth:`states`."""
        self.restart(seed)
        return self.states()
