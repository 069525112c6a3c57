"""One vehicle: a scenario on one engine, stepped from outside or run to its end.

The loop of :mod:`bulletrov.world_run` over a world of one vehicle (several:
:class:`bulletrov.fleet.Fleet`), with the vehicle's API (:class:`~bulletrov.vehicle_run.VehicleRun`)
on the simulation itself. What the run produces goes to observers (:mod:`bulletrov.observer`).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Generic, Iterable, Mapping, Sequence, TypeVar, overload

import numpy as np

from bulletrov.config import Scenario, load_scenario
from bulletrov.control.module import NavState
from bulletrov.observer import HOOKS, Observer
from bulletrov.result import RunResult
from bulletrov.vehicle_run import BLOCK, LIMITS, SimulationDiverged, VehicleRun, first_unphysical
from bulletrov.world_run import RunEnded, WorldRun

if TYPE_CHECKING:
    from bulletrov.control.system import ControlSystem
    from bulletrov.current import CurrentModel
    from bulletrov.engines.base import Engine
    from bulletrov.inputs import InputSchedule
    from bulletrov.sample import SampleLayout
    from bulletrov.sensors.base import Sensor
    from bulletrov.vehicle import VehicleModel

__all__ = ["BLOCK", "LIMITS", "RunEnded", "RunResult", "Simulation", "SimulationDiverged", "first_unphysical"]


T = TypeVar("T")


class _OfVehicle(Generic[T]):
    """A read-only attribute of the simulation that is its one vehicle's attribute of the same name."""

    def __set_name__(self, owner: type, name: str) -> None:
        self.attr = name

    @overload
    def __get__(self, sim: None, owner: type) -> "_OfVehicle[T]": ...
    @overload
    def __get__(self, sim: "Simulation", owner: type) -> T: ...
    def __get__(self, sim: "Simulation | None", owner: type) -> "T | _OfVehicle[T]":
        return self if sim is None else getattr(sim.vehicle, self.attr)


class Simulation(WorldRun):
    """A scenario on one engine, stepped from outside or run to its end (several vehicles in one
    world: :class:`bulletrov.fleet.Fleet`).

    Parameters
    ----------
    scenario
        A loaded scenario (:func:`bulletrov.config.load_scenario`), or see :meth:`from_file`.
    engine, gui
        Engine name overriding the scenario's ``engine``; open PyBullet's GUI (needs a display).
    output_dir
        The run's folder: cameras hand their frames to the observers instead of keeping them in memory
        (:meth:`from_file` with ``out`` attaches the observers that write it).
    observers
        Observers of the vehicle (:meth:`attach` adds more before the first step).
    keep
        Keep the run in memory for :meth:`run`'s :class:`~bulletrov.result.RunResult` (at ``output.rate``).
    """

    hooks = HOOKS

    def __init__(self, scenario: Scenario, engine: str | None = None, gui: bool = False,
                 output_dir: Path | None = None, observers: Iterable[Observer] = (), keep: bool = True) -> None:
        self.scenario = scenario
        name = scenario.vehicle.name
        super().__init__(scenario.label, scenario.config, scenario.world, [(name, scenario)], several=False,
                         engine=engine, gui=gui, output_dir=output_dir, vehicle_observers={name: observers},
                         keep=keep)
        self.vehicle: VehicleRun = self.vehicles[name]  #: the one vehicle (what observers read)

    @classmethod
    def from_file(cls, path: str | Path, overrides: Mapping[str, Any] | Sequence[str] | None = None,
                  out: str | Path | None = None, engine: str | None = None, plots: bool = True,
                  **kwargs: Any) -> "Simulation":
        """Load a scenario file (or a shipped scenario's name) with overrides, as ``bulletrov run``:
        ``overrides`` the dotted keys of ``--set`` (``{"simulation.duration": 60}`` or
        ``["simulation.duration=60"]``); with ``out`` the run writes the folder ``bulletrov run --out`` writes."""
        scenario = load_scenario(path, _override_list(overrides))
        name = scenario.vehicle.name
        _, observers = _folder_first(scenario, out, plots, False, (), {name: kwargs.pop("observers", ())})
        return cls(scenario, engine=engine, output_dir=Path(out) if out is not None else None,
                   observers=observers[name], **kwargs)

    # -- the vehicle --------------------------------------------------------------------------------
    def attach(self, observer: Observer) -> Observer:
        """Add an observer (before the first step of a run: it hears the whole run)."""
        return self.vehicle.attach(observer)

    observers: "_OfVehicle[list[Observer]]" = _OfVehicle()  #: the vehicle's observers, in the order they hear
    name: "_OfVehicle[str]" = _OfVehicle()  #: the vehicle's name (its vehicle file's)
    model: "_OfVehicle[VehicleModel]" = _OfVehicle()
    layout: "_OfVehicle[SampleLayout]" = _OfVehicle()
    stride: "_OfVehicle[int]" = _OfVehicle()  #: physics steps per output row (``output.rate``)
    engine: "_OfVehicle[Engine]" = _OfVehicle()
    output_dir: "_OfVehicle[Path | None]" = _OfVehicle()
    x0: "_OfVehicle[np.ndarray]" = _OfVehicle()  #: the initial 13-state (NED)
    sensors: "_OfVehicle[list[Sensor]]" = _OfVehicle()
    control: "_OfVehicle[ControlSystem | None]" = _OfVehicle()
    inputs: "_OfVehicle[InputSchedule]" = _OfVehicle()
    current: "_OfVehicle[CurrentModel]" = _OfVehicle()
    #: the true state of the CO: p_ned [m], euler [rad], nu (body FRD) at :attr:`t`
    state: "_OfVehicle[NavState]" = _OfVehicle()

    #: the vehicle's step API (:class:`~bulletrov.vehicle_run.VehicleRun`): RPM, body wrench, a bus message
    set_rpm: "_OfVehicle[Callable[[Sequence[float]], None]]" = _OfVehicle()
    set_wrench: "_OfVehicle[Callable[[Sequence[float]], None]]" = _OfVehicle()
    publish: "_OfVehicle[Callable[[str, Any], None]]" = _OfVehicle()

    # -- the run ------------------------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> NavState:
        """Back to the initial state (:meth:`~bulletrov.world_run.WorldRun.restart`); returns :attr:`state`."""
        self.restart(seed)
        return self.state

    def run(self, realtime: bool = False) -> RunResult:
        """The rest of the scenario, then the end of the run (a failure: the result's ``error``; ``realtime``:
        paced to the wall clock; Ctrl-C: status ``interrupted``, outputs finished, raised again)."""
        self._run_to_end(realtime)
        return self.result()

    def result(self) -> RunResult:
        """The run in memory (:meth:`~bulletrov.vehicle_run.VehicleRun.result`)."""
        return self.vehicle.result()


def _override_list(overrides: Mapping[str, Any] | Sequence[str] | None) -> list[Any]:
    """``{"a.b": 1}`` as (key, plain Python value) pairs, ``["a.b=1"]`` as ``--set`` text."""
    if overrides is None:
        return []
    if isinstance(overrides, Mapping):
        return [(str(key), _plain(value)) for key, value in overrides.items()]
    return [str(o) for o in overrides]


def _folder_first(scenario: Any, out: str | Path | None, plots: bool, overwrite: bool,
                  observers: Iterable[Observer], vehicle_observers: Mapping[str, Iterable[Observer]],
                  ) -> tuple[list[Observer], dict[str, list[Observer]]]:
    """(the run's, each vehicle's) observers given, those that write the run folder ``out`` first."""
    run_observers = list(observers)
    per_vehicle = {name: list(obs) for name, obs in vehicle_observers.items()}
    if out is not None:
        from bulletrov.recording.fleet_folder import folder_observers

        top, members = folder_observers(Path(out), scenario, plots=plots and scenario.config.output.plots,
                                        overwrite=overwrite)
        run_observers = top + run_observers
        for name, obs in members.items():
            per_vehicle[name] = obs + per_vehicle.get(name, [])
    return run_observers, per_vehicle


def _plain(value: Any) -> Any:
    """NumPy scalars and arrays (a sweep's values) as the Python values a scenario file would give."""
    if isinstance(value, np.ndarray | np.generic):
        return value.tolist()
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value

