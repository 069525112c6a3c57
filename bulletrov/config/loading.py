"""Loading vehicle, world and scenario files: shipped names or paths, ``base`` chains, overrides,
validation with the user's key paths, the checks across files."""

from __future__ import annotations

import copy
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pydantic import ValidationError

from bulletrov.config.catalog import check_actuators, check_control, check_sensors
from bulletrov.config.overrides import apply_overrides
from bulletrov.config.scenario import Scenario, ScenarioConfig
from bulletrov.config.vehicle import VehicleConfig
from bulletrov.errors import ConfigError
from bulletrov.fields import config_error
from bulletrov.resources import data_dir, scenario_file
from bulletrov.world.config import WorldConfig
from bulletrov.yamlio import read_mapping

if TYPE_CHECKING:
    from bulletrov.config.fleet import FleetScenario


def read_yaml(path: Path, what: str = "input file") -> dict[str, Any]:
    """Read a YAML mapping (see :mod:`bulletrov.yamlio`), the caller's own copy; every failure is a
    ConfigError naming the file (``what`` names its kind: ``scenario file``)."""
    return copy.deepcopy(read_mapping(path, what))


def _deep_merge(base: dict[str, Any], override: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for k, v in override.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _deep_merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def _resolve_ref(ref: str, kind: str, relative_to: Path) -> Path:
    """A shipped name (``minerva``) or a path (relative to ``relative_to``) of a YAML file."""
    p = Path(ref).expanduser()
    if p.suffix in (".yaml", ".yml") or "/" in ref or p.is_absolute():
        return p if p.is_absolute() else (relative_to / p).resolve()
    return data_dir(kind) / f"{ref}.yaml"


def _vehicle_raw(data: dict[str, Any], file: Path, folder: Path, seen: tuple[Path, ...]) -> dict[str, Any]:
    """Merge a raw vehicle mapping with its ``base`` chain; make ``urdf`` absolute."""
    data = dict(data)
    if isinstance(data.get("urdf"), str):
        u = Path(data["urdf"]).expanduser()
        data["urdf"] = str(u if u.is_absolute() else (folder / u).resolve())
    sub = data.get("ardusub")
    if isinstance(sub, dict) and isinstance(sub.get("params"), str):  # the SITL parameter file, like the URDF
        sub = dict(sub)
        u = Path(sub["params"]).expanduser()
        sub["params"] = str(u if u.is_absolute() else (folder / u).resolve())
        data["ardusub"] = sub
    base = data.get("base")
    if base is None:
        return data
    if not isinstance(base, str):
        raise ConfigError("expected a vehicle name or path", file, "base")
    base_path = _resolve_ref(base, "vehicles", folder)
    if base_path in seen:
        raise ConfigError(f"circular base chain through {base_path}", file, "base")
    if not os.path.lexists(base_path):
        raise ConfigError(f"base vehicle not found: {base_path}", file, "base")
    base_raw = _vehicle_raw(read_mapping(base_path, "vehicle file"), base_path, base_path.parent, seen + (base_path,))
    base_raw.pop("base", None)
    merged = _deep_merge(base_raw, data)
    return merged


def load_vehicle(ref: str | Path | dict[str, Any], relative_to: Path | None = None,
                 file_label: str | Path | None = None) -> VehicleConfig:
    """Load and validate a vehicle: a shipped name, a path, or an inline mapping (which may use ``base``)."""
    folder = relative_to or Path.cwd()
    if isinstance(ref, dict):
        file: Path | str = file_label or "<inline vehicle>"
        raw = _vehicle_raw(ref, Path(str(file)), folder, ())
        prefix = "vehicle" if file_label else ""
    else:
        path = _resolve_ref(str(ref), "vehicles", folder)
        if not os.path.lexists(path):
            raise ConfigError(f"vehicle not found: {ref}", file_label or path, "vehicle" if file_label else None)
        file = path
        raw = _vehicle_raw(read_mapping(path, "vehicle file"), path, path.parent, (path,))
        prefix = ""
    try:
        cfg = VehicleConfig.model_validate(raw)
    except ValidationError as e:
        raise config_error(e, file, prefix, data=raw, model=VehicleConfig) from None
    if not Path(cfg.urdf).is_file():
        raise ConfigError(f"URDF not found: {cfg.urdf}", file, f"{prefix + '.' if prefix else ''}urdf")
    if cfg.ardusub is not None and cfg.ardusub.params is not None and not Path(cfg.ardusub.params).is_file():
        raise ConfigError(f"parameter file not found: {cfg.ardusub.params}", file,
                          f"{prefix + '.' if prefix else ''}ardusub.params")
    return cfg


def load_world(ref: str, relative_to: Path, scenario_file: Path | str) -> WorldConfig:
    """Load and validate a world (a shipped name or a path); file paths in it become absolute."""
    path = _resolve_ref(ref, "worlds", relative_to)
    if not os.path.lexists(path):
        raise ConfigError(f"world not found: {ref}", scenario_file, "world")
    raw = read_mapping(path, "world file")
    try:
        world = WorldConfig.model_validate(raw)
    except ValidationError as e:
        raise config_error(e, path, data=raw, model=WorldConfig) from None
    if world.seabed is not None and world.seabed.texture:
        tx = Path(world.seabed.texture).expanduser()
        tx = tx if tx.is_absolute() else (path.parent / tx)
        if not tx.is_file():
            tx = data_dir("worlds") / world.seabed.texture  # the shipped textures
        if not tx.is_file():
            raise ConfigError(f"texture not found: {world.seabed.texture}", path, "seabed.texture")
        _check_image_header(tx, "texture", path, "seabed.texture")
        world.seabed.texture = str(tx.resolve())
    if world.seabed is not None and world.seabed.heightmap:
        hm = Path(world.seabed.heightmap).expanduser()
        world.seabed.heightmap = str(hm if hm.is_absolute() else (path.parent / hm).resolve())
        from bulletrov.world.seabed import load_heightmap

        try:
            load_heightmap(world.seabed)
        except ValueError as e:
            raise ConfigError(str(e), path, "seabed.heightmap") from None
    for i, ob in enumerate(world.obstacles):
        if ob.type == "mesh":
            m = Path(ob.file).expanduser()
            ob.file = str(m if m.is_absolute() else (path.parent / m).resolve())
            if not Path(ob.file).is_file():
                raise ConfigError(f"mesh not found: {ob.file}", path, f"obstacles.{i}.file")
    return world


def _check_image_header(image: Path, what: str, world_file: Path, key: str) -> None:
    """Refuse a texture by kind, size and pixel count from its header (decoded by the renderer)."""
    from bulletrov.input_files import MAX_TEXTURE_BYTES, MAX_TEXTURE_PIXELS, open_image, open_input

    try:
        with open_input(image, MAX_TEXTURE_BYTES, what) as f, open_image(f, image, MAX_TEXTURE_PIXELS, what):
            pass
    except ConfigError as e:
        raise ConfigError(f"{what} {image.name}: {e.message}", world_file, key) from None


def load_scenario_dict(raw: dict[str, Any], file: Path | None = None,
                       overrides: list[str] | None = None) -> Scenario:
    """Validate a raw scenario mapping (``file`` labels errors and anchors relative paths)."""
    scenario = _load_dict(raw, file, overrides, several=False)
    assert isinstance(scenario, Scenario)
    return scenario


def load_any_dict(raw: dict[str, Any], file: Path | None = None,
                  overrides: list[str] | None = None) -> "Scenario | FleetScenario":
    """:func:`load_scenario_dict`, or a :class:`FleetScenario` for a scenario of several vehicles."""
    return _load_dict(raw, file, overrides, several=True)


def _load_dict(raw: dict[str, Any], file: Path | None, overrides: list[str] | None,
               several: bool, vehicles: tuple[str, ...] = ()) -> "Scenario | FleetScenario":
    """A scenario loaded, and its entries checked (``vehicles``: for a vehicle of a fleet, the names of
    every vehicle in it)."""
    label: Path | str = file if file is not None else "<scenario>"
    folder = file.parent if file is not None else Path.cwd()
    raw = apply_overrides(raw, overrides or [], label)
    try:
        cfg = ScenarioConfig.model_validate(raw)
    except ValidationError as e:
        raise config_error(e, label, data=raw, model=ScenarioConfig) from None
    if cfg.vehicles is not None:
        if not several:
            raise ConfigError("a scenario of several vehicles: this command takes one (bulletrov run, bulletrov ros "
                              "and bulletrov.Fleet run several)", label, "vehicles")
        from bulletrov.config.fleet import load_fleet

        return load_fleet(raw, cfg, file, lambda member, names: _load_dict(member, file, None, False, names))
    vehicle = load_vehicle(cfg.vehicle, folder, file_label=label)
    world = load_world(cfg.world, folder, label)
    _check_against_vehicle(cfg, vehicle, label, raw)
    sensors = check_sensors(cfg.sensors, vehicle, cfg.simulation.dt, label)
    actuators = check_actuators(cfg.actuators, label, folder)
    plan = None
    if cfg.control is not None:
        plan = check_control(cfg.control, label, file.parent if file is not None else None, cfg.simulation.dt,
                             [f"sensors/{s.name}" for s in sensors], vehicles)
    return Scenario(cfg, vehicle, world, file, sensors, actuators, plan)


def load_scenario(path: str | Path, overrides: list[str] | None = None) -> Scenario:
    """Load a scenario file (a path, or the name of a shipped scenario) with ``--set`` overrides."""
    p = scenario_path(path)
    return load_scenario_dict(read_mapping(p, "scenario file"), p, overrides)


def load_any(path: str | Path, overrides: list[str] | None = None) -> "Scenario | FleetScenario":
    """:func:`load_scenario`, or a :class:`FleetScenario` for a file with ``vehicles:``."""
    p = scenario_path(path)
    return load_any_dict(read_mapping(p, "scenario file"), p, overrides)


def scenario_path(path: str | Path) -> Path:
    """A scenario file's path (a shipped scenario by its name; see :func:`bulletrov.resources.scenario_file`)."""
    p = scenario_file(path)
    return p.resolve() if p.is_file() else p


def _command_key(entry: Any) -> str:
    """The name the user gave the thruster command in an inputs mapping: ``command`` or ``rpm``."""
    return "command" if isinstance(entry, dict) and "command" in entry else "rpm"


def _check_against_vehicle(cfg: ScenarioConfig, vehicle: VehicleConfig, label: Path | str,
                           raw: dict[str, Any] | None = None) -> None:
    if cfg.output.topics and cfg.control is None:
        raise ConfigError("topics are recorded from the control bus: the scenario has no control section",
                          label, "output.topics")
    n = vehicle.thrusters.count
    raw_inputs = (raw or {}).get("inputs")
    if cfg.inputs.rpm is not None and len(cfg.inputs.rpm) != n:
        raise ConfigError(f"{len(cfg.inputs.rpm)} values for {n} thrusters of {vehicle.name}", label,
                          f"inputs.{_command_key(raw_inputs)}")
    raw_schedule = raw_inputs.get("schedule") if isinstance(raw_inputs, dict) else None
    for i, e in enumerate(cfg.inputs.schedule):
        if e.rpm is not None and len(e.rpm) != n:
            entry = raw_schedule[i] if isinstance(raw_schedule, list) and i < len(raw_schedule) else None
            raise ConfigError(f"{len(e.rpm)} values for {n} thrusters of {vehicle.name}", label,
                              f"inputs.schedule.{i}.{_command_key(entry)}")
