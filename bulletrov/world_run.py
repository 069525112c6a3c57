"""The one loop: the vehicles of a world (:class:`~bulletrov.vehicle_run.VehicleRun` each) stepped
together at fixed physics steps, from outside (:meth:`WorldRun.step`) or to the end of the scenario.

The order of a step is drawn in docs/architecture.md ("One step"): in blocks of constant input up to
the next event of any vehicle (at most :data:`~bulletrov.vehicle_run.BLOCK` steps), each vehicle's
observers, then the run's (:data:`WORLD_HOOKS`), hearing a block after it; Ctrl-C and SIGTERM held to
the end of a block (:mod:`bulletrov.signals`).
"""

from __future__ import annotations

import contextlib
import sys
import time
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping, Sequence

from bulletrov._jit import compile_ahead, mark_cache_warm, watch_compiles
from bulletrov.config import Scenario
from bulletrov.config.fleet import within
from bulletrov.control.bus import Bus
from bulletrov.engines import engine_class
from bulletrov.engines.base import SharedWorld
from bulletrov.errors import BulletrovError, ConfigError
from bulletrov.fields import seed_problem
from bulletrov.observer import HOOKS, Observer, RunEnd, Rows, overrides, tell_end
from bulletrov.signals import DeferredSignals, NoSignals, ending_on_failure
from bulletrov.vehicle_run import BLOCK, SimulationDiverged, VehicleRun, first_unphysical
from bulletrov.world.config import WorldConfig
from bulletrov.world.seabed import Seabed

#: the hooks a run's own observers hear: ``on_rows(run, {name: Rows})``, ``on_contacts(run, [FleetContact])``
WORLD_HOOKS = ("on_start", "on_rows", "on_contacts", "on_end")
#: a contact in a world of several vehicles: (t [s], vehicle, other body, point on it NED [m], normal force [N])
FleetContact = tuple[float, str, str, float, float, float, float]


class RunEnded(BulletrovError):
    """The run has ended (an error stopped it, or it was closed): ``reset()`` starts it again."""


class WorldRun:
    """Vehicles in one world, stepped from outside or run to the end (see the module docstring).

    Parameters
    ----------
    label, config, world, members
        The scenario's label (errors name it), shared configuration, world, and (name, scenario) per vehicle.
    several
        The vehicles share the world and a namespaced bus (``vehicles:``); else one vehicle has its own.
    engine, gui, output_dir, keep
        As for :class:`~bulletrov.simulation.Simulation` (several vehicles: ``DIR/NAME`` each).
    observers, vehicle_observers
        The run's observers (:data:`WORLD_HOOKS`) and each vehicle's, by name.
    """

    hooks = WORLD_HOOKS

    def __init__(self, label: Path | str, config: Any, world: WorldConfig, members: Sequence[tuple[str, Scenario]],
                 several: bool, engine: str | None = None, gui: bool = False, output_dir: Path | None = None,
                 observers: Iterable[Observer] = (), vehicle_observers: Mapping[str, Iterable[Observer]] | None = None,
                 keep: bool = True) -> None:
        self.label = label
        self.dt = float(config.simulation.dt)
        self.steps = int(round(config.simulation.duration / self.dt))  #: steps of the scenario's duration
        self.engine_name = engine or config.engine
        self.seed = int(config.simulation.seed)
        self.k = 0  #: physics steps taken
        self.several = several
        self.vehicle_names: tuple[str, ...] = tuple(name for name, _ in members)
        self.started = False
        self._ended: RunEnd | None = None
        self.seabed = Seabed.from_config(world.seabed)
        self.world: SharedWorld = (engine_class(self.engine_name).World(dt=self.dt, world=world, seabed=self.seabed,
                                                                         gui=gui)
                                   if several else SharedWorld(self.dt))
        self.bus = Bus()  #: the run's bus (with several vehicles, every vehicle's topics under its name)
        self.vehicles: dict[str, VehicleRun] = {}
        per_vehicle = vehicle_observers or {}
        try:
            for i, (name, member) in enumerate(members):
                out = (output_dir / name if several else output_dir) if output_dir is not None else None
                try:
                    self.vehicles[name] = VehicleRun(self, name, i, member, gui=gui and not several, output_dir=out,
                                                     observers=per_vehicle.get(name, ()), keep=keep,
                                                     shared_scene=several, namespaced=several)
                except ConfigError as e:
                    raise (within(e, f"vehicles.{i}", label) if several else e) from None
            self._new_episode()
        except BaseException:
            self._release()
            raise
        self._observers: list[Observer] = []
        self._hooks: dict[str, list[Any]] = {h: [] for h in self.hooks}
        self._observer_errors: list[str] = []
        for obs in observers:
            self.attach(obs)
        self._signals: Any = NoSignals()
        self._held_signal = False  #: the last Ctrl-C / SIGTERM was held to the end of a block

    # -- observers ----------------------------------------------------------------------------------
    def attach(self, observer: Observer) -> Observer:
        """Add an observer of the run (before the first step: it hears the whole run)."""
        if self.started and self._ended is None:
            raise RuntimeError("attach observers before the first step (or after reset())")
        unheard = [h for h in HOOKS if h not in self.hooks and overrides(observer, h)]
        if unheard:
            raise TypeError(f"{type(observer).__name__} implements {', '.join(unheard)}, which {type(self).__name__}'s "
                            f"observers do not hear (they hear {', '.join(self.hooks)}): attach it to a vehicle")
        self._observers.append(observer)
        self._hooks = {h: [getattr(o, h) for o in self._observers if overrides(o, h)] for h in self.hooks}
        return observer

    def _notify(self, hook: str, *args: Any) -> None:
        for fn in self._hooks[hook]:
            fn(self, *args)

    @property
    def observer_errors(self) -> list[str]:
        """Observers that failed to finish (their files may be short): the run's, then each vehicle's."""
        errors = list(self._observer_errors)
        for v in self.vehicles.values():
            errors.extend(f"{v.name}: {p}" if self.several else p for p in v.observer_errors)
        return errors

    # -- the step API -------------------------------------------------------------------------------
    @property
    def end(self) -> RunEnd | None:
        """How the run ended (None while it goes)."""
        return self._ended

    @property
    def t(self) -> float:
        """Simulated time [s]."""
        return self.k * self.dt

    @property
    def done(self) -> bool:
        """The scenario's duration is reached (or the run ended)."""
        return self._ended is not None or self.k >= self.steps

    @property
    def wall_time(self) -> float:
        """Seconds spent stepping so far."""
        return self._wall

    def step(self, n: int = 1) -> None:
        """Advance ``n`` physics steps; an error inside ends the run and is raised (Ctrl-C: at a block's end)."""
        if n < 0:
            raise ValueError(f"step: n must be >= 0, got {n}")
        if self._ended is not None:
            raise RunEnded(f"the run has ended ({self._ended.status}): reset() to start again")
        self._go(self.k + n, DeferredSignals() if n > 1 else NoSignals(), reraise=True)

    def _run_to_end(self, realtime: bool) -> None:
        """The rest of the scenario, then the end of the run (Ctrl-C is raised again)."""
        if self._ended is None:
            self._go(self.steps, DeferredSignals(), reraise=False, realtime=realtime, finish=True)

    def _go(self, target: int, signals: DeferredSignals | NoSignals, reraise: bool, realtime: bool = False,
            finish: bool = False) -> None:
        """Step to ``target`` (then, with ``finish``, end the run); a failure ends it (raised with ``reraise``)."""
        self._start()
        self._held_signal = False
        with ending_on_failure(self._end, reraise=reraise, interrupted=self._end_interrupted), signals:
            self._signals = signals
            with self._timing_compiles():
                self._advance(target, realtime=realtime)
            if finish:
                self._finish()

    def close_run(self, status: str = "ok") -> None:
        """End the run where it is (the sample at :attr:`t` the last row); ``status``: ``ok``, ``ended`` (SITL)."""
        if self._ended is None and self.started:
            with ending_on_failure(self._end, reraise=False):
                self._finish(status)

    def fail(self, error: str) -> None:
        """End the run with an error found outside the loop (a driver that gave up): status ``error``."""
        if self._ended is None:
            self._end("error", error)

    def interrupt(self) -> None:
        """End the run as interrupted (a driver caught Ctrl-C or SIGTERM between two calls of :meth:`step`)."""
        if self._ended is None and self.started:
            self._end("interrupted")

    def restart(self, seed: int | None = None) -> None:
        """Back to the initial state, ``seed`` (None: the current one; 0 <= seed < 2^63) reseeding every random
        stream; observers of a run already started hear its end (status ``reset``) and start again."""
        if seed is not None:  # (checked before the run in progress ends)
            if isinstance(seed, bool) or int(seed) != seed:
                raise ValueError(f"reset: a seed is a whole number, got {seed!r}")
            problem = seed_problem(int(seed))
            if problem is not None:
                raise ValueError(f"reset: {problem}")
        if self.started and self._ended is None:
            if self.done:  # stepped to the end: the run ends as `bulletrov run` ends it
                self.close_run()
            else:
                self._end("reset")
        if seed is not None:
            self.seed = int(seed)
        self._new_episode()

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

    def __enter__(self) -> Any:
        return self

    def __exit__(self, exc_type: object, exc: object, tb: object) -> None:
        if exc_type is not None and self._ended is None and self.started:
            status = "interrupted" if isinstance(exc, KeyboardInterrupt) else "error"
            self._end(status, None if status == "interrupted" else f"{type(exc).__name__}: {exc}")
        self.close()

    # -- the loop -----------------------------------------------------------------------------------
    def _new_episode(self) -> None:
        self.k = 0
        self.bus = Bus()
        for i, v in enumerate(self.vehicles.values()):
            try:
                v.build_episode(self.seed, self.bus)
            except ConfigError as e:
                raise (within(e, f"vehicles.{i}", self.label) if self.several else e) from None
        self.started = False
        self._ended = None
        self._wall, self._max_lag, self._paced, self._compile_time = 0.0, 0.0, False, 0.0

    def _start(self) -> None:
        if not self.started:
            # the kernels the run needs, compiled (or loaded) before the clock; Ctrl-C here: not started
            compile_ahead([w for v in self.vehicles.values() for w in v.warm_ups()])
            self.started = True
            self._notify("on_start")  # the run's folder first: the vehicles' folders go inside it
            for v in self.vehicles.values():
                v.start()

    def _publish_truths(self, k: int) -> None:
        """Every vehicle's truth on NAME/nav/truth when some control system ticks at step k."""
        members = self.vehicles.values()
        if any(v.ticks_at(k) for v in members):
            for v in members:
                v.publish_truth(k)

    def _advance(self, target: int, realtime: bool = False) -> None:
        """Step every vehicle until ``k == target``."""
        members = list(self.vehicles.values())
        dt, world, several = self.dt, self.world, self.several
        rows = [v.rows for v in members]
        block = min(BLOCK, max(1, int(round(0.01 / dt)))) if realtime else BLOCK
        self._paced = self._paced or realtime
        k_start, t0, wall0 = self.k, time.perf_counter(), self._wall
        try:
            while self.k < target:
                k = self.k
                m = min(block - k % block, target - k)
                if several:
                    self._publish_truths(k)
                inputs = []
                for v in members:
                    rpm, wrench, m = v.before_block(k, m)
                    inputs.append((rpm, wrench))
                world.advance(inputs, m, rows)
                bad = [(p, v) for p, v in ((first_unphysical(r[:m, 0:13]), v) for r, v in zip(rows, members))
                       if p is not None]
                taken = min((p[0] for p, _ in bad), default=m)  # keep the steps before a divergence
                self._contacts()
                self.k = k + taken
                for v in members:
                    v.after_block(k, taken)
                if self._hooks["on_rows"] and taken:
                    self._notify("on_rows", {v.name: Rows(k, dt, r[:taken]) for v, r in zip(members, rows)})
                if bad:
                    (_, cause), v = min(bad, key=lambda item: item[0][0])
                    who = f"vehicle {v.name} diverged" if several else "diverged"
                    raise SimulationDiverged(f"{who} at t = {self.t:.6g} s: {cause}")
                self._between_blocks(realtime, t0, k_start)  # Ctrl-C, SIGTERM, the wall clock
        finally:
            self._wall = wall0 + time.perf_counter() - t0

    def _contacts(self) -> None:
        """The run's observers hear the block's contacts, both bodies named (two vehicles' once)."""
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

    def _between_blocks(self, realtime: bool, t0: float, k_start: int) -> None:
        """A held Ctrl-C or SIGTERM acts now; with ``realtime`` wait for the wall clock (from ``t0``)."""
        if self._signals.pending:
            self._held_signal = True  # delivered here, between two blocks: the run is at a step
            self._signals.deliver()
        if realtime:
            lag = (time.perf_counter() - t0) - (self.k - k_start) * self.dt
            if lag < 0.0:
                time.sleep(-lag)
            elif lag > self._max_lag:
                self._max_lag = lag

    def _finish_rows(self) -> None:
        """The last row of every vehicle: the sample at step k, no step taken."""
        for v in self.vehicles.values():
            v.finish_row(self.k)

    def _finish(self, status: str = "ok") -> None:
        """The last row of every vehicle at step k, then the end of the run."""
        self._finish_rows()
        mark_cache_warm()
        self._end(status)

    def _end_interrupted(self) -> None:
        """The end of a run Ctrl-C or SIGTERM stopped (held to a block's end: the last row as :meth:`close_run`)."""
        if self._held_signal and self._ended is None:
            with contextlib.suppress(Exception):  # the run ends interrupted all the same, its log kept
                self._finish_rows()
        self._end("interrupted")

    def _end(self, status: str, error: str | None = None, error_is_config: bool = False) -> None:
        """Every vehicle's observers hear the end, then the run's (failures go to :attr:`observer_errors`)."""
        if self._ended is not None:
            return
        end = RunEnd(status=status, steps=self.k, t=self.t, wall_time=self._wall, error=error,
                     error_is_config=error_is_config, max_lag=self._max_lag if self._paced else None,
                     compile_time=self._compile_time)
        self._ended = end
        for v in self.vehicles.values():
            v.end(end)
        tell_end(self._hooks["on_end"], self, end, self._observer_errors)

    @contextlib.contextmanager
    def _timing_compiles(self) -> Iterator[None]:
        """While inside, numba's compiling (or loading) time goes to the run's compile time."""
        _listen_to_compiles()
        _stepping.append(self)
        try:
            yield
        finally:
            _stepping.pop()


_stepping: list[WorldRun] = []  #: the runs inside their loop, innermost last
_compile_started: list[float] = []
_listening = False


def _listen_to_compiles() -> None:
    """One listener for the process (one per call of ``step`` would cost 13 us) timing compilations."""
    global _listening
    if _listening or "numba" not in sys.modules:
        return

    def begin() -> None:
        _compile_started.append(time.perf_counter())

    def done() -> None:
        if _compile_started:
            spent = time.perf_counter() - _compile_started.pop()
            if _stepping:
                _stepping[-1]._compile_time += spent

    watch_compiles(begin, done)
    _listening = True
