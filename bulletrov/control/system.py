"""The control system of a scenario: modules wired by topic on a bus, stepped at their rates.

Sensors publish each measurement on ``sensors/NAME`` when it is delivered. Each control tick (a
physics step at which some module is due) the simulation publishes the true state on ``nav/truth``
(and the true current on ``env/current``), the due modules step in stage order (planners,
estimators, guidance, controllers), and the RPM on the thruster topic (``control.thrusters``) drives
ThrustForces until the next tick. An input port reads the latest message of its topic, or, when the
port is queued, the list of every message since the module's previous tick. Scheduled switches
change the thruster topic, or the topic a module input reads, at the first tick at or after their time.
"""

from __future__ import annotations

import math
import signal
import threading
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from bulletrov._jit import watch_compiles
from bulletrov.config.catalog import ControlPlan
from bulletrov.config.control import COMMON_KEYS, ControlConfig
from bulletrov.control.bus import Bus, Queue
from bulletrov.control.messages import Guidance
from bulletrov.control.module import Module, ModuleContext, NavState
from bulletrov.errors import BulletrovError, ConfigError


class TickTimeout(BaseException):
    """A module's tick ran past ``control.tick_timeout`` (raised by the watchdog's alarm; a
    BaseException so that a module's own ``except Exception`` cannot swallow it)."""


class Watchdog:
    """Wall-clock limit on each control tick (SIGALRM; only in the main thread of a system that has
    it, elsewhere no limit). The alarm's handler is installed at the first tick and put back by
    :meth:`stop` (the end of the run); each tick arms and disarms the timer (one system call each).
    The clock stops while numerical kernels compile or load (a module's first tick after install
    compiles its kernels, which may take longer than the limit)."""

    def __init__(self, timeout: float) -> None:
        self.timeout = float(timeout)
        self.enabled = self.timeout > 0 and hasattr(signal, "setitimer")
        self._previous: Any = None
        self._installed = False
        self._armed = False
        self._paused_left = 0.0
        self._unwatch: Any = None

    @staticmethod
    def _fire(signum: int, frame: Any) -> None:
        raise TickTimeout()

    def _pause(self) -> None:
        if self._armed:
            self._paused_left = signal.setitimer(signal.ITIMER_REAL, 0.0)[0]

    def _resume(self) -> None:
        if self._armed and self._paused_left > 0.0:
            signal.setitimer(signal.ITIMER_REAL, self._paused_left)

    def __enter__(self) -> "Watchdog":
        if self.enabled and not self._installed and threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGALRM, self._fire)
            self._unwatch = watch_compiles(self._pause, self._resume)
            self._installed = True
        if self._installed:
            signal.setitimer(signal.ITIMER_REAL, self.timeout)
            self._armed = True
        return self

    def __exit__(self, *exc: object) -> None:
        if self._installed:
            self._armed = False
            signal.setitimer(signal.ITIMER_REAL, 0.0)

    def stop(self) -> None:
        """Put the previous SIGALRM handler back."""
        if self._installed:
            self.__exit__()
            signal.signal(signal.SIGALRM, self._previous)
            self._unwatch()
            self._installed = False


class ModuleError(BulletrovError):
    """A module broke its contract or raised; ``config`` says whether it is a configuration error."""

    def __init__(self, message: str, config: bool = False) -> None:
        super().__init__(message)
        self.config = config


@dataclass
class _Slot:
    module: Module
    period: int
    inputs: dict[str, str]
    outputs: dict[str, str]
    queued: set[str]  #: input ports that receive every message since the previous tick


def build_control(cfg: ControlConfig, plan: ControlPlan, label: str, context: ModuleContext,
                  bus: Bus | None = None) -> "ControlSystem":
    """Instantiate the modules of ``plan`` (``cfg`` as checked at load) on ``bus``; a module that cannot
    start is a ConfigError naming its entry."""
    slots: list[_Slot] = []
    for i, spec in enumerate(plan.modules):
        try:
            module = spec.cls(spec.name, dict(spec.params), replace(context, rate=spec.rate))
        except ConfigError:
            raise
        except Exception as e:
            raise ConfigError(f"module {spec.name} cannot start: {type(e).__name__}: {e}", label,
                              f"control.modules.{i}") from None
        slots.append(_Slot(module, spec.period, dict(spec.inputs), dict(spec.outputs), set(spec.queued)))
    return ControlSystem(slots, cfg, context.n_thrusters, bus if bus is not None else Bus())


class ControlSystem:
    """Modules on a bus with their rates, the thruster topic and the switch schedule."""

    def __init__(self, slots: list[_Slot], cfg: ControlConfig, n_thrusters: int, bus: Bus) -> None:
        self.modules = [s.module for s in slots]  #: in the scenario's order
        self.slots = sorted(slots, key=lambda s: s.module.stage)  # stable: scenario order within a stage
        self.bus = bus
        self.thruster_topic = cfg.thrusters
        self.switches = sorted(cfg.switches, key=lambda s: s.t)
        self.n_thrusters = n_thrusters
        self.switch_log: list[tuple[float, str]] = []  #: (t, what) per switch taken
        self.watchdog = Watchdog(float(cfg.tick_timeout))
        #: each tick publishes the true state on nav/truth (off where the simulation publishes it itself,
        #: as with several vehicles, whose truths all go out before any of them ticks)
        self.publishes_truth = True
        #: per module: its queued ports' queues
        self._queues: dict[str, dict[str, Queue]] = {
            s.module.name: {port: bus.queue(s.inputs[port]) for port in s.queued} for s in self.slots}

    def resolved_entries(self, entries: list[dict[str, Any]]) -> list[dict[str, Any]]:
        """The scenario's module entries with each module's validated parameters as it runs with them
        (defaults filled in, derived gains included), for ``scenario.resolved.yaml``."""
        out = []
        for entry, module in zip(entries, self.modules):
            if module.settings is None or not hasattr(module.settings, "model_dump"):
                out.append(dict(entry))
                continue
            common = {k: v for k, v in entry.items() if k in COMMON_KEYS}
            out.append({**common, **module.settings.model_dump(mode="json")})
        return out

    def due(self, k: int) -> bool:
        return any(k % s.period == 0 for s in self.slots)

    def steps_to_next(self, k: int) -> int:
        return min(s.period - k % s.period for s in self.slots) if self.slots else 1 << 60

    def set_thrusters(self, topic: str, t: float = math.nan) -> None:
        """Switch the topic the thrusters follow (takes effect at the next control tick); the modules
        publishing on it hear of it (:meth:`Module.activated`)."""
        self.thruster_topic = topic
        self.switch_log.append((t, f"thrusters <- {topic}"))
        nav = self.bus.value("nav/truth")
        for slot in self.slots:
            if topic in slot.outputs.values():
                slot.module.activated(t, nav)

    def rewire(self, module: str, port: str, topic: str, t: float = math.nan) -> None:
        """Let ``module`` read ``port`` from ``topic`` from the next control tick on."""
        slot = next(s for s in self.slots if s.module.name == module)
        slot.inputs[port] = topic
        queues = self._queues[module]
        if port in queues:  # a queued port follows its new topic from now on
            queues[port].unsubscribe()
            queues[port] = self.bus.queue(topic)
        self.switch_log.append((t, f"{module}.{port} <- {topic}"))

    def tick(self, k: int, t: float, x_ned: np.ndarray, current_ned: np.ndarray | None = None) -> np.ndarray | None:
        """One control tick; returns the RPM on the thruster topic (None while it has none). The true
        current, when given, is published on ``env/current`` (for plots and reference controllers)."""
        bus = self.bus
        if self.publishes_truth:
            bus.publish("nav/truth", NavState.from_state(x_ned, t), t, "simulation")
        if current_ned is not None:
            bus.publish("env/current", np.array(current_ned, dtype=float), t, "simulation")
        while self.switches and self.switches[0].t <= t + 1e-9:
            sw = self.switches.pop(0)
            if sw.thrusters is not None:
                self.set_thrusters(sw.thrusters, t)
            else:
                self.rewire(str(sw.module), str(sw.input), str(sw.topic), t)
        with self.watchdog as dog:
            for slot in self.slots:
                if k % slot.period:
                    continue
                self._step_module(slot, t, dog)
        rpm = None
        if self.thruster_topic is not None:
            val = bus.value(self.thruster_topic)
            if val is not None:
                try:
                    rpm = np.asarray(val, dtype=float)
                except (TypeError, ValueError):
                    rpm = np.full(0, np.nan)
                who = bus.latest(self.thruster_topic).publisher  # type: ignore[union-attr]
                if rpm.shape != (self.n_thrusters,):  # a broken contract: bad input
                    raise ModuleError(f"module {who} published RPM of shape {rpm.shape} on {self.thruster_topic} "
                                      f"(the vehicle has {self.n_thrusters} thrusters)", config=True)
                if not np.all(np.isfinite(rpm)):  # a module that failed while running
                    raise ModuleError(f"module {who} published a non-finite RPM at t = {t:g} s on "
                                      f"{self.thruster_topic}: {np.array2string(rpm, precision=4)}")
        return rpm

    def _step_module(self, slot: _Slot, t: float, dog: Watchdog) -> None:
        """One module's tick: its inputs from the bus, its outputs onto it, within the time limit."""
        m, bus = slot.module, self.bus
        queues = self._queues[m.name]
        ins = {port: (queues[port].drain() if port in queues else bus.value(topic))
               for port, topic in slot.inputs.items()}
        try:
            outs = m.step(t, ins) or {}
        except TickTimeout:
            raise ModuleError(f"module {m.name} did not finish its tick at t = {t:g} s within {dog.timeout:g} s "
                              "of wall time (control.tick_timeout)") from None
        except Exception as e:
            raise ModuleError(f"module {m.name} raised {type(e).__name__}: {e}") from None
        if not isinstance(outs, dict):
            raise ModuleError(f"module {m.name}: step() must return a dict of port: value", config=True)
        for port, value in outs.items():
            if port not in slot.outputs:
                raise ModuleError(f"module {m.name} published on undeclared port {port!r}", config=True)
            bus.publish(slot.outputs[port], value, t, m.name)

    def close(self) -> None:
        """The run ended: the watchdog's alarm handler goes."""
        self.watchdog.stop()

    def driver(self) -> _Slot | None:
        """The slot of the module publishing on the thruster topic (None when none does)."""
        for slot in self.slots:
            if self.thruster_topic in slot.outputs.values():
                return slot
        return None

    def active_guidance(self) -> Guidance | None:
        """The guidance the module driving the thrusters reads (None for DP or plug-ins without one)."""
        slot = self.driver()
        if slot is not None and "guidance" in slot.inputs:
            g = self.bus.value(slot.inputs["guidance"])
            return g if isinstance(g, Guidance) else None
        return None

    def desired_speed(self) -> float | None:
        """The speed the module driving the thrusters aims at now (None when it declares none)."""
        slot = self.driver()
        return None if slot is None else slot.module.speed_setpoint()

    def active_path(self) -> np.ndarray | None:
        """Waypoints of the path behind the active guidance (via its path/waypoints input)."""
        slot = self.driver()
        if slot is None or "guidance" not in slot.inputs:
            return None
        topic = slot.inputs["guidance"]
        for g in self.slots:
            if topic in g.outputs.values():
                for port in ("path", "waypoints"):
                    if port in g.inputs:
                        v = self.bus.value(g.inputs[port])
                        if v is not None:
                            return v.waypoints if hasattr(v, "waypoints") else v.path
        return None

    def navigation(self) -> NavState | None:
        """The state the module driving the thrusters navigates by, when that is not the truth (an
        estimate); None on ``nav/truth``."""
        slot = self.driver()
        if slot is None or "nav" not in slot.inputs:
            return None
        topic = slot.inputs["nav"]
        nav = self.bus.value(topic)
        return nav if topic != "nav/truth" and isinstance(nav, NavState) else None

    def graph(self) -> tuple[list[tuple[str, str]], list[tuple[str, str]], set[str]]:
        """(module -> topic edges, topic -> module edges, names in the active loop) for drawing."""
        pub = [(s.module.name, topic) for s in self.slots for topic in s.outputs.values()]
        sub = [(topic, s.module.name) for s in self.slots for topic in s.inputs.values()]
        active: set[str] = set()
        frontier = [self.thruster_topic] if self.thruster_topic else []
        while frontier:
            topic = frontier.pop()
            if topic in active:
                continue
            active.add(topic)
            for s in self.slots:
                if topic in s.outputs.values() and s.module.name not in active:
                    active.add(s.module.name)
                    frontier.extend(s.inputs.values())
        return pub, sub, active
