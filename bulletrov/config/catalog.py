"""The catalog step of loading: every ``type:`` of a scenario resolved to its class through
:mod:`bulletrov.registry` and every entry checked against it, so that a scenario that loads builds.

Checked: sensor entries by their type's ``Config``, actuator entries by their ``Params``, module
entries by their class (name, rate, ports, ``Params``, ``check_settings``, queued ports), and the
wiring: every topic read is published by a module, a sensor, the simulation (``nav/truth``,
``env/current``) or from outside (``control.external``), or by another vehicle of the fleet
(:func:`check_foreign_reads`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from bulletrov.config.control import COMMON_KEYS, ControlConfig
from bulletrov.config.vehicle import VehicleConfig
from bulletrov.errors import ConfigError, excerpt
from bulletrov.fields import config_error, steps_per_period
from bulletrov.registry import ACTUATORS, MODULES, SENSORS
from bulletrov.sensors.config import SensorConfig

#: topics the simulation publishes on every vehicle's bus
SIMULATION_TOPICS = ("nav/truth", "env/current")


@dataclass(frozen=True)
class ModuleSpec:
    """One checked ``control.modules`` entry: what the control system instantiates (read only)."""

    cls: type  #: the Module subclass
    name: str
    rate: float  #: [Hz]
    period: int  #: physics steps per tick
    inputs: dict[str, str]  #: input port -> topic
    outputs: dict[str, str]  #: output port -> topic
    queued: frozenset[str]  #: input ports that get every message since the previous tick
    params: dict[str, Any]  #: the entry's parameters (its own keys and those under ``params:``)


@dataclass(frozen=True)
class ForeignRead:
    """An input read from another vehicle's topic (``/rov2/nav/estimate``), checked by the fleet."""

    topic: str
    key: str  #: the entry's key, within the vehicle's scenario
    what: str  #: ``"follow reads leader from"``, for the message


@dataclass(frozen=True)
class ControlPlan:
    """A checked ``control:`` section: its modules in the scenario's order, the topics the vehicle's
    bus has (relative names) and the reads from other vehicles."""

    modules: tuple[ModuleSpec, ...]
    topics: frozenset[str]
    foreign: tuple[ForeignRead, ...] = ()


def check_sensors(entries: list[Any], vehicle: VehicleConfig, dt: float, label: Path | str) -> list[SensorConfig]:
    """Validate each ``sensors:`` entry with its type's model; name unnamed ones after their type."""
    out: list[SensorConfig] = []
    names: set[str] = set()
    for i, raw in enumerate(entries):
        key = f"sensors.{i}"
        if not isinstance(raw, dict):
            raise ConfigError("expected a mapping with a 'type'", label, key)
        kind = raw.get("type")
        model = SENSORS.schema(SENSORS.resolve(kind, label, f"{key}.type"))
        assert model is not None and issubclass(model, SensorConfig)
        try:
            sc = model.model_validate(raw)
        except ValidationError as e:
            raise config_error(e, label, key, data=raw, model=model) from None
        steps_per_period(sc.rate, dt, label, f"{key}.rate")
        if isinstance(sc.mount, str) and sc.mount not in vehicle.mounts:
            raise ConfigError(f"vehicle {vehicle.name} has no mount {excerpt(sc.mount)} (has: "
                              f"{', '.join(sorted(vehicle.mounts)) or 'none'})", label, f"{key}.mount")
        name = sc.name or str(kind)
        if sc.name is None and name in names:
            j = 2
            while f"{kind}_{j}" in names:
                j += 1
            name = f"{kind}_{j}"
        if name in names:
            raise ConfigError(f"two sensors named {excerpt(name)}", label, f"{key}.name")
        names.add(name)
        sc.name = name
        out.append(sc)
    return out


def check_actuators(entries: list[Any], label: Path | str, base_dir: Path) -> list[tuple[type, dict[str, Any]]]:
    """(class, parameters) of each ``actuators:`` entry: a built-in type or a FILE.py:Class plug-in,
    its parameters checked by the class's ``Params``."""
    out: list[tuple[type, dict[str, Any]]] = []
    for i, entry in enumerate(entries):
        key = f"actuators.{i}"
        kind = entry.get("type") if isinstance(entry, dict) else None
        if not isinstance(kind, str):
            raise ConfigError("expected a mapping with a 'type'", label, f"{key}.type")
        cls = ACTUATORS.resolve(kind, label, f"{key}.type", base_dir)
        params = {k: v for k, v in entry.items() if k != "type"}
        model = ACTUATORS.schema(cls)
        if model is not None:
            try:
                model.model_validate(params)
            except ValidationError as e:
                raise config_error(e, label, key, data=params, model=model) from None
        out.append((cls, params))
    return out


def check_control(cfg: ControlConfig, label: Path | str, base_dir: Path | None, dt: float,
                  sensor_topics: list[str], vehicles: tuple[str, ...] = ()) -> ControlPlan:
    """Resolve and check every module entry of ``cfg`` and its wiring (``sensor_topics``: the vehicle's
    ``sensors/NAME``; ``vehicles``: the fleet's vehicle names, empty for one vehicle)."""
    names: set[str] = set()
    specs = [_module_spec(i, entry, label, base_dir, dt, names) for i, entry in enumerate(cfg.modules)]
    published: dict[str, str] = {}
    for i, spec in enumerate(specs):
        for port, topic in spec.outputs.items():
            if topic in published:
                raise ConfigError(f"{spec.name} and {published[topic]} both publish on {topic!r}: give one "
                                  f"of them outputs: {{{port}: another/topic}}", label, f"control.modules.{i}.outputs")
            published[topic] = spec.name
    available = {*published, *SIMULATION_TOPICS, *sensor_topics, *cfg.external}

    def unpublished(topic: str, key: str, what: str) -> ConfigError:
        if topic.startswith("/"):
            return ConfigError(f"{what} {topic!r}: no vehicle named {topic[1:].split('/')[0]!r} (vehicles: "
                               f"{', '.join(vehicles) or 'this scenario has one, its topics are relative'})", label, key)
        return ConfigError(f"{what} {topic!r}, which nothing publishes (published: {', '.join(sorted(available))})",
                           label, key)

    foreign: list[ForeignRead] = []
    for i, (entry, spec) in enumerate(zip(cfg.modules, specs)):
        given = entry.get("inputs") or {}
        for port, topic in spec.inputs.items():
            if topic in available:
                continue
            key = f"control.modules.{i}.inputs.{port}" if port in given else (
                f"control.modules.{i}.sensors" if port.startswith("sensor_") else f"control.modules.{i}")
            what = f"{spec.name} reads {port} from"
            if topic.startswith("/") and topic[1:].split("/")[0] in vehicles:
                foreign.append(ForeignRead(topic, key, what))
            else:
                raise unpublished(topic, key, what)
    if cfg.thrusters is not None and cfg.thrusters not in available:
        raise unpublished(cfg.thrusters, "control.thrusters", "the thrusters follow")
    for j, sw in enumerate(cfg.switches):
        if sw.module is not None:
            spec = next((s for s in specs if s.name == sw.module), None)
            if spec is None:
                raise ConfigError(f"no module named {sw.module!r}", label, f"control.switches.{j}.module")
            if sw.input not in spec.inputs:
                raise ConfigError(f"{sw.module} has no input {sw.input!r}", label, f"control.switches.{j}.input")
        topic, key = (sw.thrusters, "thrusters") if sw.thrusters is not None else (sw.topic, "topic")
        if topic not in available:
            raise unpublished(str(topic), f"control.switches.{j}.{key}", "the switch names")
    return ControlPlan(tuple(specs), frozenset(available), tuple(foreign))


def _module_spec(i: int, entry: Any, label: Path | str, base_dir: Path | None, dt: float,
                 names: set[str]) -> ModuleSpec:
    """One module entry resolved and checked against its class (``names``: those of the entries before)."""
    key = f"control.modules.{i}"
    if not isinstance(entry, dict) or not isinstance(entry.get("type"), str):
        raise ConfigError("expected a mapping with a 'type'", label, f"{key}.type")
    kind = entry["type"]
    cls: Any = MODULES.resolve(kind, label, f"{key}.type", base_dir)
    name = str(entry.get("name") or (kind if kind in MODULES else kind.rsplit(":", 1)[1]))
    if name in names:
        raise ConfigError(f"two modules named {name!r}", label, f"{key}.name")
    names.add(name)
    rate = entry.get("rate", 10.0)
    if isinstance(rate, bool) or not isinstance(rate, (int, float)) or rate <= 0:
        raise ConfigError(f"must be a positive number [Hz], got {rate!r}", label, f"{key}.rate")
    period = steps_per_period(rate, dt, label, f"{key}.rate")
    inputs = cls.input_ports(entry)
    outputs = dict(cls.outputs)
    for what, ports in (("inputs", inputs), ("outputs", outputs)):
        given = entry.get(what) or {}
        if not isinstance(given, dict):
            raise ConfigError("expected a mapping of port: topic", label, f"{key}.{what}")
        for port, topic in given.items():
            if port not in ports:
                raise ConfigError(f"{name} has no {what[:-1]} port {port!r} (has: {', '.join(ports) or 'none'})",
                                  label, f"{key}.{what}.{port}")
            if not isinstance(topic, str) or not topic:
                raise ConfigError("a topic name is a non-empty string", label, f"{key}.{what}.{port}")
            ports[port] = topic
    params = {k: v for k, v in entry.items() if k not in COMMON_KEYS and k != "params"}
    nested = entry.get("params", {})
    if not isinstance(nested, dict):
        raise ConfigError("expected a mapping of parameters", label, f"{key}.params")
    for k, v in nested.items():
        if k in params:
            raise ConfigError(f"{k!r} is given both in the entry and in its params", label, f"{key}.params.{k}")
        params[k] = v
    model = MODULES.schema(cls)
    if model is not None:
        try:
            settings = model.model_validate(params)
        except ValidationError as e:
            loc = e.errors()[0]["loc"]
            raise config_error(e, label, f"{key}.params" if loc and loc[0] in nested else key, model=model) from None
        cls.check_settings(settings, str(label), key, base_dir)
    queued = set(cls.queued_ports(entry))
    extra = entry.get("queued", [])
    if not isinstance(extra, list) or not all(isinstance(p, str) for p in extra):
        raise ConfigError("expected a list of input port names", label, f"{key}.queued")
    for j, port in enumerate(extra):
        if port not in inputs:
            raise ConfigError(f"{name} has no input port {port!r} (has: {', '.join(inputs) or 'none'})", label,
                              f"{key}.queued.{j}")
        queued.add(port)
    return ModuleSpec(cls, name, float(rate), period, inputs, outputs, frozenset(queued), params)


def check_foreign_reads(members: list[tuple[str, Any]], label: Path | str) -> None:
    """Every input a module reads from another vehicle (``/rov2/nav/estimate``) is a topic that vehicle
    has: a typo is a one-line error at load, as for a vehicle's own topics (``members``: the fleet's
    (name, Scenario) in order)."""
    topics = {name: member.topics for name, member in members}
    for i, (_, member) in enumerate(members):
        for read in (member.plan.foreign if member.plan is not None else ()):
            name, _, rest = read.topic[1:].partition("/")
            have = topics[name]
            if rest not in have:
                raise ConfigError(f"{read.what} {read.topic!r}, which {name} does not publish (it publishes: "
                                  f"{', '.join(sorted(have))})", label, f"vehicles.{i}.{read.key}")
