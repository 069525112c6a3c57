"""Several vehicles in one world: a :class:`Fleet` steps them together.

Each vehicle is a :class:`FleetVehicle`: what a single-vehicle :class:`~bulletrov.simulation.Simulation`
has (its sensors, control system, inputs, observers and output folder), with its engine on the world
the fleet owns, where the vehicles collide with each other and with the world's bodies, and its
sensors see the others. The bus is shared and namespaced per vehicle, as ROS names are: a vehicle's
modules publish and read ``nav/truth`` as ``NAME/nav/truth``; a module reads another vehicle's topic by
its absolute name (``/rov1/nav/truth``).

Within a physics step k, in this order: when some control system is due, every vehicle's truth on
``NAME/nav/truth``; then each vehicle in the order listed: its current, its due sensors, its due
modules; then the world advances every vehicle in lockstep, in blocks of constant input up to the next
event of any vehicle. The first vehicle draws its random streams from the
scenario's seed (a fleet of one is the single-vehicle run, byte for byte), the others from the seed and
their place in the list; the current's variation is the water's, one for all.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from bulletrov._jit import compile_ahead, mark_cache_warm
from bulletrov.config import FleetScenario, load_any
from bulletrov.config.fleet import within
from bulletrov.control.bus import Bus, BusView
from bulletrov.control.module import NavState
from bulletrov.engines import engine_class
from bulletrov.errors import ConfigError
from bulletrov.observer import Observer, Rows, RunEnd
from bulletrov.result import RunResult, empty_result
from bulletrov.loop import NoSignals, SteppedRun
from bulletrov.simulation import BLOCK, Simulation, SimulationDiverged, _override_list, first_unphysical
from bulletrov.world.seabed import Seabed

#: the hooks a fleet's own observers hear (a vehicle's observers hear all of :data:`bulletrov.observer.HOOKS`):
#: ``on_rows(fleet, {name: Rows})`` with every vehicle's samples of a block, ``on_contacts(fleet, [FleetContact])``
FLEET_HOOKS = ("on_start", "on_rows", "on_contacts", "on_end")
#: a contact in a fleet: (t [s], vehicle, other body, contact point on the other body NED [m], normal force [N])
FleetContact = tuple[float, str, str, float, float, float, float]


def vehicle_seed(seed: int, index: int) -> int:
    """The seed of vehicle ``index`` (0: the scenario's own; the others independent streams)."""
    if index == 0:
        return int(seed)
    return int(np.random.SeedSequence([int(seed), int(index)]).generate_state(1)[0])


class FleetVehicle(Simulation):
    """One vehicle of a :class:`Fleet`: its state, inputs (:meth:`set_rpm`, :meth:`set_wrench`), bus
    view (:meth:`publish`), sensors, control and observers; stepped, reset and closed by the fleet."""

    def __init__(self, fleet: "Fleet", name: str, index: int, scenario: Any, output_dir: Path | None,
                 observers: Iterable[Observer], keep: bool) -> None:
        self.fleet = fleet
        self.name = name  #: the vehicle's name: its namespace on the bus and its output folder
        self.index = index
        self.vehicle_names = tuple(fleet.scenario.names)
        super().__init__(scenario, engine=fleet.engine_name, output_dir=output_dir, observers=observers, keep=keep)

    def _create_engine(self, gui: bool, **kwargs: Any) -> Any:
        engine = super()._create_engine(gui, scene=self.fleet.world)
        self.fleet.world.add(engine, self.name)
        return engine

    def _new_bus(self) -> Any:
        return BusView(self.fleet.bus, self.name)

    def _water_seed(self, seed: int) -> int:
        return self.fleet.seed

    def _build_episode(self, seed: int) -> None:
        super()._build_episode(vehicle_seed(seed, self.index))

    def _build_control(self, seed: int) -> Any:
        control = super()._build_control(seed)
        if control is not None:
            control.publishes_truth = False  # the fleet publishes every vehicle's truth before any tick
        return control

    def _stepped_by_fleet(self, *args: object, **kwargs: object) -> Any:
        raise RuntimeError(f"vehicle {self.name} is stepped with its fleet: Fleet.step(), run(), reset(), "
                           "close_run(), fail() and interrupt()")

    step = run = reset = close_run = fail = interrupt = _stepped_by_fleet  # type: ignore[assignment]

    def result(self) -> RunResult:
        """This vehicle's run in memory; ends the fleet's run if it has not ended (as
        :meth:`Simulation.result` ends its own)."""
        if self.fleet.end is None:
            self.fleet.close_run()
        if self._ended is None:  # the fleet has not taken a step: nothing to end, no rows
            return empty_result(self, RunEnd("ok", self.k, self.t, self._wall))
        return super().result()

    def close(self) -> None:
        """Release the vehicle's sensors and engine (the fleet closes the world)."""
        for s in getattr(self, "sensors", []):
            s.close()
        self.engine.close()


class Fleet(SteppedRun):
    """Several vehicles in one world (a scenario with ``vehicles:``), stepped from outside or run to the end.

    The step API of :class:`~bulletrov.simulation.Simulation` for all of them (:meth:`step`, :meth:`run`,
    :meth:`reset`, :meth:`close`, :attr:`t`, :meth:`publish` on absolute topics) and, per vehicle by name,
    ``fleet["rov1"]`` (:class:`FleetVehicle`: ``state``, ``set_rpm``, ``set_wrench``, ``publish``, ``attach``).

    Parameters
    ----------
    scenario
        A loaded scenario of several vehicles (:func:`bulletrov.config.load_any`), or see :meth:`from_file`.
    engine, gui, keep
        As for :class:`~bulletrov.simulation.Simulation` (the engine of every vehicle).
    output_dir
        Folder under which each vehicle's sensors write what they write themselves (``DIR/NAME/``).
    observers
        Observers of the fleet (they hear :data:`FLEET_HOOKS`: the start, every contact with both bodies
        named, the end).
    vehicle_observers
        Observers per vehicle name (they hear that vehicle's run, as a single vehicle's observers do).
    """

    hooks = FLEET_HOOKS

    def __init__(self, scenario: FleetScenario, engine: str | None = None, gui: bool = False,
                 output_dir: Path | None = None, observers: Iterable[Observer] = (),
                 vehicle_observers: Mapping[str, Iterable[Observer]] | None = None, keep: bool = True) -> None:
        cfg = scenario.config
        self.scenario = scenario
        self.dt = float(cfg.simulation.dt)
        self.steps = int(round(cfg.simulation.duration / self.dt))  #: steps of the scenario's duration
        self.engine_name = engine or cfg.engine
        self.seed = int(cfg.simulation.seed)
        self.k = 0
        self._started, self._ended = False, None
        self.seabed = Seabed.from_config(scenario.world.seabed)
        self.world = engine_class(self.engine_name).World(dt=self.dt, world=scenario.world, seabed=self.seabed,
                                                          gui=gui)
        self.bus = Bus()  #: the shared bus (every vehicle's topics under its name)
        self.vehicles: dict[str, FleetVehicle] = {}
        per_vehicle = vehicle_observers or {}
        try:
            for i, (name, member) in enumerate(scenario.members):
                try:
                    self.vehicles[name] = FleetVehicle(
                        self, name, i, member, output_dir / name if output_dir is not None else None,
                        per_vehicle.get(name, ()), keep)
                except ConfigError as e:
                    raise within(e, f"vehicles.{i}", scenario.label) from None
            self._check_foreign_reads()
        except BaseException:
            self._release()
            raise
        self.observers: list[Observer] = []
        self._hooks: dict[str, list[Any]] = {h: [] for h in self.hooks}
        self.observer_errors: list[str] = []  #: observers that failed to finish (their files may be short)
        for obs in observers:
            self.attach(obs)
        self._rows = [np.zeros((BLOCK, v.layout.size)) for v in self.vehicles.values()]
        self._signals: Any = NoSignals()
        self._held_signal = False  #: the last Ctrl-C / SIGTERM was held to the end of a block
        self._new_episode()

    def _check_foreign_reads(self) -> None:
        """Every input a module reads from another vehicle (``/rov2/nav/estimate``) is a topic that
        vehicle has: a typo is a one-line error at load, as for a vehicle's own topics."""
        for i, v in enumerate(self.vehicles.values()):
            for topic, key, what in (v.control.foreign_reads if v.control is not None else []):
                name, _, rest = topic[1:].partition("/")
                other = self.vehicles[name]
                have = other.control.available_topics if other.control is not None else frozenset(
                    {"nav/truth", *(f"sensors/{s.name}" for s in other.sensors)})
                if rest not in have:
                    raise ConfigError(f"{what} {topic!r}, which {name} does not publish (it publishes: "
                                      f"{', '.join(sorted(have))})", self.scenario.label, f"vehicles.{i}.{key}")

    @classmethod
    def from_file(cls, path: str | Path, overrides: Mapping[str, Any] | Sequence[str] | None = None,
                  out: str | Path | None = None, engine: str | None = None, plots: bool = True,
                  **kwargs: Any) -> "Fleet":
        """Load a scenario of several vehicles (a file or a shipped scenario's name) with overrides, as
        ``bulletrov run``; with ``out`` the run writes the folder ``bulletrov run --out`` writes."""
        scenario = load_any(path, _override_list(overrides))
        if not isinstance(scenario, FleetScenario):
            raise ConfigError("lists one vehicle (no 'vehicles:'): use bulletrov.Simulation", scenario.label)
        observers = list(kwargs.pop("observers", ()))
        vehicle_observers = {name: list(obs) for name, obs in kwargs.pop("vehicle_observers", {}).items()}
        if out is not None:
            from bulletrov.recording.fleet_folder import fleet_folders

            folder, members = fleet_folders(Path(out), scenario, plots=plots and scenario.config.output.plots)
            observers.insert(0, folder)
            for name, obs in members.items():
                vehicle_observers.setdefault(name, []).insert(0, obs)
        return cls(scenario, engine=engine, output_dir=Path(out) if out is not None else None, observers=observers,
                   vehicle_observers=vehicle_observers, **kwargs)

    # -- vehicles and observers ---------------------------------------------------------------------
    def __getitem__(self, name: str) -> FleetVehicle:
        """The vehicle ``name`` (KeyError naming the vehicles there are)."""
        try:
            return self.vehicles[name]
        except KeyError:
            raise KeyError(f"no vehicle named {name!r} (vehicles: {', '.join(self.vehicles)})") from None

    @property
    def names(self) -> list[str]:
        return list(self.vehicles)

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
        """Every vehicle back to its initial state (see :meth:`Simulation.reset`); ``seed`` reseeds all.
        Returns :meth:`states`."""
        if self._started and self._ended is None:
            if self.done:
                self.close_run()
            else:
                self._end("reset")
        if seed is not None:
            self.seed = int(seed)
        self._new_episode()
        return self.states()

    def close(self) -> None:
        """Finish the outputs (the run ends at :attr:`t`) and release the world."""
        try:
            if self._ended is None:
                self.close_run()
        finally:
            self._release()

    def _release(self) -> None:
        for v in self.vehicles.values():
            v.close()
        self.world.close()

    # -- the loop -----------------------------------------------------------------------------------
    def _new_episode(self) -> None:
        self.k = 0
        self.bus = Bus()
        for v in self.vehicles.values():
            v._build_episode(self.seed)
        self._started = False
        self._ended: RunEnd | None = None
        self._wall, self._max_lag, self._paced, self._compile_time = 0.0, 0.0, False, 0.0

    def _start(self) -> None:
        if not self._started:
            compile_ahead([w for v in self.vehicles.values() for w in v._warm_ups()])  # Ctrl-C: not started
            self._started = True
            self._notify("on_start")  # the fleet's folder first: the vehicles' folders go inside it
            for v in self.vehicles.values():
                v._start()

    def _publish_truths(self, k: int) -> None:
        """Every vehicle's truth on NAME/nav/truth, when some control system ticks at step k."""
        members = self.vehicles.values()
        if not any(v.control is not None and v.control.due(k) for v in members):
            return
        t = k * self.dt
        for v in members:
            v.bus.publish("nav/truth", NavState.from_state(v.engine.state_ned(), t), t, "simulation")

    def _advance(self, target: int, realtime: bool = False) -> None:
        """Step every vehicle until ``k == target``."""
        members = list(self.vehicles.values())
        dt, world, rows = self.dt, self.world, self._rows
        block = min(BLOCK, max(1, int(round(0.01 / dt)))) if realtime else BLOCK
        self._paced = self._paced or realtime
        k_start, t0, wall0 = self.k, time.perf_counter(), self._wall
        try:
            while self.k < target:
                k = self.k
                m = min(block - k % block, target - k)
                self._publish_truths(k)
                inputs = []
                for v in members:
                    rpm, wrench, m = v._before_block(k, m)
                    inputs.append((rpm, wrench))
                world.advance(inputs, m, rows)
                problems = [(first_unphysical(r[:m, 0:13]), v) for r, v in zip(rows, members)]
                bad = [(p, v) for p, v in problems if p is not None]
                taken = min((p[0] for p, _ in bad), default=m)
                self._contacts()
                for v, r in zip(members, rows):
                    v._after_block(k, taken, r)
                self.k = k + taken
                if self._hooks["on_rows"] and taken:
                    self._notify("on_rows", {v.name: Rows(k, dt, r[:taken]) for v, r in zip(members, rows)})
                if bad:
                    (_, cause), v = min(bad, key=lambda item: item[0][0])
                    raise SimulationDiverged(f"vehicle {v.name} diverged at t = {self.t:.6g} s: {cause}")
                self._between_blocks(realtime, t0, k_start)  # Ctrl-C, SIGTERM, the wall clock
        finally:
            self._wall = wall0 + time.perf_counter() - t0
            for v in members:
                v._wall = self._wall

    def _contacts(self) -> None:
        """The fleet's observers hear the contacts of the block with both bodies named (a contact between
        two vehicles once, from the one listed first)."""
        if not self._hooks["on_contacts"]:
            return
        order = {name: i for i, name in enumerate(self.vehicles)}
        found: list[FleetContact] = []
        for i, (name, v) in enumerate(self.vehicles.items()):
            label = v.engine.contact_body_name
            for t, b, n, e, d, f in v.engine.contacts:
                other = label(b)
                if order.get(other, len(order)) < i:
                    continue
                found.append((t, name, other, n, e, d, f))
        if found:
            found.sort(key=lambda c: c[0])
            self._notify("on_contacts", found)

    def _finish(self) -> None:
        """The last row of every vehicle at step k, then the end of the run."""
        self._finish_rows()
        mark_cache_warm()
        self._end("ok")

    def _finish_rows(self) -> None:
        for v in self.vehicles.values():
            v._finish_row()

    def _end(self, status: str, error: str | None = None, error_is_config: bool = False) -> None:
        if self._ended is not None:
            return
        for v in self.vehicles.values():
            v._wall = self._wall
            v._max_lag, v._paced = self._max_lag, self._paced  # the fleet's pacing is each vehicle's
            v._compile_time = self._compile_time
            v._end(status, error, error_is_config)
            self.observer_errors.extend(f"{v.name}: {problem}" for problem in v.observer_errors)
        self._ended = RunEnd(status=status, steps=self.k, t=self.t, wall_time=self._wall, error=error,
                             error_is_config=error_is_config, max_lag=self._max_lag if self._paced else None,
                             compile_time=self._compile_time)
        self._tell_end(self._ended)
