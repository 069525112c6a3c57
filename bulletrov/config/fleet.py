"""Scenarios of several vehicles in one world (``vehicles:``): each entry is the part of a scenario that
belongs to one vehicle; the rest (world, engine, environment, simulation, output) is shared.

Each entry is loaded as the single-vehicle scenario it would be on its own (the shared sections plus its
own), so every check of a vehicle, its sensors and its control applies unchanged; errors name the key
within ``vehicles.I``.
"""

from __future__ import annotations

import copy
import re
from pathlib import Path
from typing import Any, Callable

from bulletrov.config.catalog import check_foreign_reads
from bulletrov.config.scenario import VEHICLE_KEYS, Scenario, ScenarioConfig
from bulletrov.errors import ConfigError, excerpt
from bulletrov.world.config import WorldConfig

#: the sections every vehicle shares
SHARED_KEYS = ("world", "engine", "environment", "simulation", "output")
#: a vehicle's name: its output folder and its bus / ROS namespace
NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
#: names a vehicle cannot have: the run's output folders beside the vehicles' own
RESERVED_NAMES = {"rosbag2": "ROS 2 bag folder"}
#: the keys of a vehicle's entry besides its name: its sections, and ``ros`` (its part of the ROS bridge)
ENTRY_KEYS = (*VEHICLE_KEYS, "ros")
#: ``ros:`` keys of the one node every vehicle shares (the top-level ``ros:``; ``command_timeout`` there is
#: every vehicle's default)
ROS_NODE_KEYS = ("namespace", "rate", "sync_period", "sync_timeout")
#: ``ros:`` keys of a vehicle's entry
ROS_VEHICLE_KEYS = ("publish", "subscribe", "command_timeout")


class FleetScenario:
    """A loaded scenario of several vehicles: the shared sections and one :class:`Scenario` per vehicle
    (in the order listed), each as it would run alone."""

    def __init__(self, config: ScenarioConfig, members: list[tuple[str, Scenario]], file: Path | None) -> None:
        self.config = config
        self.members = members
        self.file = file

    @property
    def label(self) -> str:
        return str(self.file) if self.file else "<scenario>"

    @property
    def names(self) -> list[str]:
        return [name for name, _ in self.members]

    @property
    def world(self) -> WorldConfig:
        return self.members[0][1].world

    def resolved(self) -> dict[str, Any]:
        """The scenario with everything resolved: the shared sections, then each vehicle's."""
        first = self.members[0][1].resolved()
        d: dict[str, Any] = {k: first[k] for k in ("world", "engine", "environment", "simulation")}
        d["output"] = self.config.output.model_dump(mode="json")
        ros = first["ros"]  # the node's keys are every vehicle's; its namespace NS/NAME gives NS
        root = ros["namespace"].rsplit("/", 1)[0]
        d["ros"] = {**({"namespace": root} if root else {}), **{k: ros[k] for k in ROS_NODE_KEYS if k != "namespace"}}
        d["vehicles"] = []
        for name, member in self.members:
            r = member.resolved()
            d["vehicles"].append({"name": name, **{k: r[k] for k in VEHICLE_KEYS if k in r},
                                  "ros": {k: r["ros"][k] for k in ROS_VEHICLE_KEYS}})
        return d


def load_fleet(raw: dict[str, Any], cfg: ScenarioConfig, file: Path | None,
               load_member: Callable[[dict[str, Any], tuple[str, ...]], Scenario]) -> FleetScenario:
    """The vehicles of a validated scenario with ``vehicles:`` (``raw``: the file with its overrides;
    ``load_member(part, names)`` loads one vehicle's part as a single-vehicle scenario of the same file,
    ``names`` those of the fleet's vehicles: its modules may read their topics)."""
    label = file if file is not None else "<scenario>"
    entries = raw["vehicles"]
    names = tuple(dict.fromkeys(e["name"] for e in entries if isinstance(e, dict) and isinstance(e.get("name"), str)
                                and NAME.match(e["name"])))
    members: list[tuple[str, Scenario]] = []
    for i, entry in enumerate(entries):
        key = f"vehicles.{i}"
        if not isinstance(entry, dict):
            raise ConfigError("expected a mapping with a 'name' and the vehicle's sections", label, key)
        name = entry.get("name")
        if not isinstance(name, str) or not NAME.match(name):
            raise ConfigError(f"a vehicle needs a name of letters, digits and _ (starting with a letter), got "
                              f"{excerpt(name)}", label, f"{key}.name")
        if name in (n for n, _ in members):
            raise ConfigError(f"two vehicles named {name!r}", label, f"{key}.name")
        unknown = [k for k in entry if k != "name" and k not in ENTRY_KEYS]
        if unknown:
            raise ConfigError(f"not a key of a vehicle's entry (has: name, {', '.join(ENTRY_KEYS)})", label,
                              f"{key}.{unknown[0]}")
        member_raw = {k: copy.deepcopy(raw[k]) for k in SHARED_KEYS if k in raw}
        member_raw.update({k: copy.deepcopy(entry[k]) for k in VEHICLE_KEYS if k in entry})
        member_raw["ros"] = member_ros(raw.get("ros"), entry.get("ros"), name, label, key)
        output = dict(member_raw.get("output") or {})
        output.pop("topics", None)  # the whole bus is recorded once, by the fleet
        output.pop("bag", None)  # (one bag of all vehicles, by the fleet)
        member_raw["output"] = output
        try:
            member = load_member(member_raw, names)
        except ConfigError as e:
            raise within(e, key, label) from None
        if name in member.world.body_names():
            raise ConfigError(f"{name!r} is the name of a body of the world {member.world.name!r} (contacts could "
                              "not tell them apart)", label, f"{key}.name")
        if name in RESERVED_NAMES:
            raise ConfigError(f"{name!r} is the name of the run's {RESERVED_NAMES[name]}", label, f"{key}.name")
        _check_other_vehicle_ports(member_raw.get("control"), name, label, key)
        members.append((name, member))
    if cfg.output.topics and all(m.config.control is None for _, m in members):
        raise ConfigError("topics are recorded from the control bus: no vehicle has a control section", label,
                          "output.topics")
    check_foreign_reads(members, label)
    return FleetScenario(cfg, members, file)


def _check_other_vehicle_ports(control: Any, name: str, label: Path | str, key: str) -> None:
    """Refuse a module of vehicle ``name`` whose port that must read another vehicle (a follower's
    leader, see ``Module.from_other_vehicle``) reads this vehicle's own topics."""
    from bulletrov.registry import MODULES

    modules = control.get("modules") if isinstance(control, dict) else None
    for j, entry in enumerate(modules if isinstance(modules, list) else []):
        kind = entry.get("type") if isinstance(entry, dict) else None
        cls = MODULES[kind] if isinstance(kind, str) and kind in MODULES else None  # (plug-ins: none have such ports)
        if cls is None or not cls.from_other_vehicle:
            continue
        given = entry.get("inputs") if isinstance(entry.get("inputs"), dict) else {}
        ports = {**cls.input_ports(entry), **given}
        for port in sorted(cls.from_other_vehicle):
            topic = ports.get(port)
            if not isinstance(topic, str) or (topic.startswith("/") and topic[1:].split("/")[0] != name):
                continue
            where = f"{key}.control.modules.{j}." + (f"inputs.{port}" if port in given else port)
            raise ConfigError(f"{entry.get('name') or cls.type_name} on {name} would follow {name} itself ({port} "
                              f"from {topic!r}): the {port} must be another vehicle", label, where)


def member_ros(shared: Any, own: Any, name: str, label: Path | str, key: str) -> dict[str, Any]:
    """The ``ros:`` section vehicle ``name`` runs with: the node's keys of the top-level ``ros:``, its
    ``command_timeout`` unless the entry gives one, the entry's ``publish`` / ``subscribe`` (a relative ROS
    name there is the vehicle's: ``ekf/odom`` is ``NS/NAME/ekf/odom``), and the namespace ``NS/NAME``
    (NS: the top-level ``ros.namespace``, none by default)."""
    shared = dict(shared) if isinstance(shared, dict) else {}
    for k in ("publish", "subscribe"):
        if shared.get(k):
            raise ConfigError("with 'vehicles:' this goes into each vehicle's entry (its ros: section)", label,
                              f"ros.{k}")
    if own is None:
        own = {}
    if not isinstance(own, dict):
        raise ConfigError(f"expected a mapping ({', '.join(ROS_VEHICLE_KEYS)}), got {excerpt(own)}", label,
                          f"{key}.ros")
    for k in own:
        if k in ROS_NODE_KEYS:
            raise ConfigError("one node runs every vehicle: give it in the top-level ros: section", label,
                              f"{key}.ros.{k}")
        if k not in ROS_VEHICLE_KEYS:
            raise ConfigError(f"not a key of a vehicle's ros: section (has: {', '.join(ROS_VEHICLE_KEYS)})", label,
                              f"{key}.ros.{k}")
    root = str(shared.get("namespace", "")).strip("/")
    namespace = "/" + "/".join(p for p in (root, name) if p)
    out: dict[str, Any] = {k: copy.deepcopy(shared[k]) for k in (*ROS_NODE_KEYS, "command_timeout") if k in shared}
    out["namespace"] = namespace
    if "command_timeout" in own:
        out["command_timeout"] = own["command_timeout"]
    for section in ("publish", "subscribe"):
        mapping = own.get(section)
        if mapping is None:
            continue
        if not isinstance(mapping, dict):
            raise ConfigError(f"expected a mapping bus topic -> ROS topic, got {excerpt(mapping)}", label,
                              f"{key}.ros.{section}")
        out[section] = {bus: (t if not isinstance(t, str) or t.startswith("/") else f"{namespace}/{t}")
                        for bus, t in mapping.items()}
    return out


def within(error: ConfigError, prefix: str, label: Path | str) -> ConfigError:
    """``error`` about a vehicle's section of this file, with its key under the vehicle's entry."""
    if error.file == str(label) and error.key and error.key.split(".")[0] in ENTRY_KEYS:
        return ConfigError(error.message, error.file, f"{prefix}.{error.key}")
    return error
