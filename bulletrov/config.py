"""Typed, strictly validated models of vehicle, world and scenario files.

Every problem with an input file becomes a :class:`~bulletrov.errors.ConfigError` naming the file and
the dotted key (``scenarios/x.yaml: initial.position_ned: expected 3 numbers, got 2``). Unknown keys
are errors. Relative paths resolve against the folder of the file that names them.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Annotated, Any, Literal, Union

import numpy as np
from pydantic import BaseModel, BeforeValidator, Field, ValidationError, model_validator

from bulletrov.errors import ConfigError, excerpt
from bulletrov.fields import Cubic, KeyProblem, Mat3, Mat6, Mat6xN, Number, ScalarOrVec, Strict, Vec3, Vec6, VecN, \
    config_error, positive_definite, steps_per_period
from bulletrov.resources import data_dir
from bulletrov.control.system import ControlConfig
from bulletrov.sensors.config import MountConfig, SensorConfig
from bulletrov.world.config import WorldConfig
from bulletrov.yamlio import loads, read_mapping

# --------------------------------------------------------------------------------------------------
# Vehicle file


class ThrustersConfig(Strict):
    """``thrusters:`` of a vehicle file. N thrusters = number of allocation columns."""

    diameter: ScalarOrVec = Field(description="propeller diameter(s) [m]")
    kt_forward: Cubic = Field(description="K_T(J) cubic for n > 0, highest power first")
    kt_reverse: Cubic = Field(description="K_T(J) cubic for n < 0, highest power first")
    advance_velocity: Literal["surge", "axial", "none"] = "surge"
    max_rpm: ScalarOrVec = Field(description="RPM saturation (one or per thruster)")
    allocation: Mat6xN = Field(description="6xN thrust allocation matrix T, tau = T f")
    loss_forward: VecN = Field(description="thrust-loss factor per thruster for n > 0")
    loss_reverse: VecN = Field(description="thrust-loss factor per thruster for n < 0")
    time_constant: ScalarOrVec = Field(0.0, description="first-order lag of the shaft speed behind the "
                                                        "command [s] (one or per thruster); 0: none, as the thesis")

    @property
    def count(self) -> int:
        return len(self.allocation[0])

    @model_validator(mode="after")
    def _check_sizes(self) -> "ThrustersConfig":
        n = self.count
        for key in ("loss_forward", "loss_reverse"):
            if len(getattr(self, key)) != n:
                raise KeyProblem(key, f"{len(getattr(self, key))} values for {n} thrusters (allocation has {n} columns)")
        for key in ("diameter", "max_rpm"):
            val = getattr(self, key)
            vals = val if isinstance(val, list) else [val]
            if isinstance(val, list) and len(val) != n:
                raise KeyProblem(key, f"{len(val)} values for {n} thrusters (allocation has {n} columns)")
            if any(v <= 0 for v in vals):
                raise KeyProblem(key, "must be positive")
        tc = self.time_constant if isinstance(self.time_constant, list) else [self.time_constant]
        if isinstance(self.time_constant, list) and len(tc) != n:
            raise KeyProblem("time_constant", f"{len(tc)} values for {n} thrusters (allocation has {n} columns)")
        if any(v < 0 for v in tc):
            raise KeyProblem("time_constant", "must not be negative")
        return self

    def per_thruster(self, key: str) -> np.ndarray:
        """A scalar-or-list key as an (N,) array."""
        val = getattr(self, key)
        return np.array(val if isinstance(val, list) else [val] * self.count, dtype=float)


class VehicleConfig(Strict):
    """A vehicle file (SI units, body FRD at the CO)."""

    name: str
    base: str | None = None
    urdf: str = Field(description="URDF file (geometry; its inertial is generated from this file)")
    mass: Number
    inertia_co: Mat3 = Field(description="inertia about the CO [kg m^2], body FRD")
    cog: Vec3
    cob: Vec3
    buoyancy: Number | None = None
    volume: Number | None = None
    added_mass: Mat6
    linear_damping: Mat6
    quadratic_damping: Mat6
    thrusters: ThrustersConfig
    mounts: dict[str, MountConfig] = Field(default_factory=dict,
                                           description="named sensor mounts (position FRD [m], euler_deg)")

    @model_validator(mode="after")
    def _check_physics(self) -> "VehicleConfig":
        if self.mass <= 0:
            raise KeyProblem("mass", f"must be positive, got {self.mass}")
        if (self.buoyancy is None) == (self.volume is None):
            raise KeyProblem("buoyancy", "give exactly one of 'buoyancy' (N) or 'volume' (m^3)")
        for key in ("buoyancy", "volume"):
            v = getattr(self, key)
            if v is not None and v < 0:
                raise KeyProblem(key, f"must not be negative, got {v}")
        i_co = np.array(self.inertia_co)
        if not np.allclose(i_co, i_co.T, atol=1e-9 * max(1.0, np.abs(i_co).max())):
            raise KeyProblem("inertia_co", "must be symmetric")
        r = np.array(self.cog)
        i_cg = i_co - self.mass * (np.dot(r, r) * np.eye(3) - np.outer(r, r))
        if not positive_definite(i_cg):
            raise KeyProblem("inertia_co", "is not a physical inertia: the inertia about the COG "
                            "(parallel-axis theorem with mass and cog) is not positive definite")
        m_a = np.array(self.added_mass)
        if not np.allclose(m_a, m_a.T, atol=1e-9 * max(1.0, np.abs(m_a).max())):
            raise KeyProblem("added_mass", "must be symmetric")
        from bulletrov.hydro import rigid_body_mass

        if not positive_definite(rigid_body_mass(self.mass, r, i_co) + m_a):
            raise KeyProblem("added_mass", "M_RB + M_A is not positive definite")
        return self


# --------------------------------------------------------------------------------------------------
# Scenario file


class GaussMarkovConfig(Strict):
    """A slowly varying part of the current (first-order Gauss-Markov per horizontal component)."""

    std: Number = Field(description="stationary standard deviation per component [m/s]")
    time_constant: Number = Field(description="correlation time T [s]")

    @model_validator(mode="after")
    def _check(self) -> "GaussMarkovConfig":
        if self.std < 0:
            raise KeyProblem("std", "must not be negative")
        if self.time_constant <= 0:
            raise KeyProblem("time_constant", "must be positive")
        return self


class CurrentConfig(Strict):
    """A current varying with depth and time (``bulletrov.current``)."""

    profile: list[Vec3] | None = Field(None, description="rows [depth, north, east] (m, m/s), depths increasing")
    variation: GaussMarkovConfig | None = None
    update_period: Number = Field(0.1, description="the engines hold the current this long [s]")

    @model_validator(mode="after")
    def _check(self) -> "CurrentConfig":
        if self.profile is not None:
            depths = [row[0] for row in self.profile]
            if not depths or any(b <= a for a, b in zip(depths, depths[1:])):
                raise KeyProblem("profile", "rows [depth, north, east] with depths increasing")
        if self.update_period <= 0:
            raise KeyProblem("update_period", "must be positive")
        return self


class EnvironmentConfig(Strict):
    water_density: Number = 1025.0
    gravity: Number = 9.81
    current_ned: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    current: CurrentConfig | None = None

    @model_validator(mode="after")
    def _check(self) -> "EnvironmentConfig":
        if self.water_density <= 0:
            raise KeyProblem("water_density", "must be positive")
        if self.gravity < 0:
            raise KeyProblem("gravity", "must not be negative")
        if self.current is not None and self.current.profile is not None and any(self.current_ned):
            raise KeyProblem("current_ned", "give either current_ned or current.profile")
        return self


class InitialConfig(Strict):
    position_ned: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 5.0])
    euler_deg: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    velocity_body: Vec6 = Field(default_factory=lambda: [0.0] * 6)


class SimulationConfig(Strict):
    dt: Number = 0.01
    duration: Number = 30.0
    seed: int = 0
    integrator: Literal["euler", "rk4"] = Field("euler", description="reference engine only")

    @model_validator(mode="after")
    def _check(self) -> "SimulationConfig":
        if self.dt <= 0:
            raise KeyProblem("dt", f"must be positive, got {self.dt}")
        if self.duration <= 0:
            raise KeyProblem("duration", f"must be positive, got {self.duration}")
        if self.duration / self.dt > 1e9:
            raise KeyProblem("duration", "more than 1e9 steps")
        return self


class ScheduleEntry(Strict):
    t: Number
    rpm: VecN | None = None
    wrench_body: Vec6 | None = None

    @model_validator(mode="after")
    def _check(self) -> "ScheduleEntry":
        if self.rpm is None and self.wrench_body is None:
            raise KeyProblem("rpm", "a schedule entry needs 'rpm' and/or 'wrench_body'")
        return self


class InputsConfig(Strict):
    rpm: VecN | None = None
    wrench_body: Vec6 | None = None
    schedule: list[ScheduleEntry] = Field(default_factory=list)

    @model_validator(mode="after")
    def _check(self) -> "InputsConfig":
        ts = [e.t for e in self.schedule]
        if any(b <= a for a, b in zip(ts, ts[1:])):
            raise KeyProblem("schedule", "entries must have strictly increasing t")
        if ts and ts[0] < 0:
            raise KeyProblem("schedule", "t must not be negative")
        return self


def _topics(x: Any) -> bool | list[str]:
    if isinstance(x, bool) or (isinstance(x, list) and all(isinstance(t, str) and t for t in x)):
        return x
    raise ValueError(f"true, false or a list of topic names / shell patterns, got {excerpt(x)}")


class OutputConfig(Strict):
    rate: Number | None = Field(None, description="rows per simulated second; default: every physics step")
    plots: bool = True
    topics: Annotated[Union[bool, list[str]], BeforeValidator(_topics)] = Field(
        False, description="record the control bus to topics.mcap: true for every topic, or a list of names / "
                           "shell patterns")

    @model_validator(mode="after")
    def _check(self) -> "OutputConfig":
        if self.rate is not None and self.rate <= 0:
            raise KeyProblem("rate", "must be positive")
        return self


class ScenarioConfig(Strict):
    """A scenario file."""

    vehicle: Union[str, dict[str, Any]] = "minerva"
    world: str = "open_water"
    engine: str = Field("bullet", description="an engine of bulletrov.engines.ENGINES")
    environment: EnvironmentConfig = Field(default_factory=EnvironmentConfig)
    initial: InitialConfig = Field(default_factory=InitialConfig)
    simulation: SimulationConfig = Field(default_factory=SimulationConfig)
    inputs: InputsConfig = Field(default_factory=InputsConfig)
    output: OutputConfig = Field(default_factory=OutputConfig)
    sensors: list[dict[str, Any]] = Field(default_factory=list, description="sensor entries (type, rate, ...)")
    control: ControlConfig | None = None

    @model_validator(mode="after")
    def _check_engine(self) -> "ScenarioConfig":
        from bulletrov.engines import ENGINES

        if self.engine not in ENGINES:
            raise KeyProblem("engine", f"unknown engine {self.engine!r} (has: {', '.join(sorted(ENGINES))})")
        return self


# --------------------------------------------------------------------------------------------------
# Loading


def read_yaml(path: Path) -> dict[str, Any]:
    """Read a YAML mapping (see :mod:`bulletrov.yamlio`); every failure is a ConfigError naming the file."""
    return read_mapping(path)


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
    base = data.get("base")
    if base is None:
        return data
    if not isinstance(base, str):
        raise ConfigError("expected a vehicle name or path", file, "base")
    base_path = _resolve_ref(base, "vehicles", folder)
    if base_path in seen:
        raise ConfigError(f"circular base chain through {base_path}", file, "base")
    if not base_path.is_file():
        raise ConfigError(f"base vehicle not found: {base_path}", file, "base")
    base_raw = _vehicle_raw(read_yaml(base_path), base_path, base_path.parent, seen + (base_path,))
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
        if not path.is_file():
            raise ConfigError(f"vehicle not found: {ref}", file_label or path, "vehicle" if file_label else None)
        file = path
        raw = _vehicle_raw(read_yaml(path), path, path.parent, (path,))
        prefix = ""
    try:
        cfg = VehicleConfig.model_validate(raw)
    except ValidationError as e:
        raise config_error(e, file, prefix, data=raw) from None
    if not Path(cfg.urdf).is_file():
        raise ConfigError(f"URDF not found: {cfg.urdf}", file, f"{prefix + '.' if prefix else ''}urdf")
    return cfg


def load_world(ref: str, relative_to: Path, scenario_file: Path | str) -> WorldConfig:
    """Load and validate a world (a shipped name or a path); file paths in it become absolute."""
    path = _resolve_ref(ref, "worlds", relative_to)
    if not path.is_file():
        raise ConfigError(f"world not found: {ref}", scenario_file, "world")
    raw = read_yaml(path)
    try:
        world = WorldConfig.model_validate(raw)
    except ValidationError as e:
        raise config_error(e, path, data=raw) from None
    if world.seabed is not None and world.seabed.texture:
        tx = Path(world.seabed.texture).expanduser()
        tx = tx if tx.is_absolute() else (path.parent / tx)
        if not tx.is_file():
            tx = data_dir("worlds") / world.seabed.texture  # the shipped textures
        if not tx.is_file():
            raise ConfigError(f"texture not found: {world.seabed.texture}", path, "seabed.texture")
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


def parse_override(text: str) -> tuple[str, Any]:
    """``KEY=VALUE`` with a dotted key and a YAML value."""
    if "=" not in text:
        raise ConfigError(f"--set expects KEY=VALUE, got {excerpt(text)}", "command line", "--set")
    key, value = text.split("=", 1)
    key = key.strip()
    parsed = loads(value, "command line", key) if value.strip() else ""
    return key, parsed


def _annotation_has_path(ann: Any, parts: list[str]) -> bool:
    """Whether a field of type ``ann`` has the dotted sub-path ``parts`` (list items by index)."""
    import types
    import typing

    if not parts:
        return True
    origin = typing.get_origin(ann)
    if origin is Union or origin is types.UnionType:
        return any(_annotation_has_path(a, parts) for a in typing.get_args(ann) if a is not type(None))
    if origin is typing.Annotated:
        return _annotation_has_path(typing.get_args(ann)[0], parts)
    if isinstance(ann, type) and issubclass(ann, BaseModel):
        return _model_has_path(ann, parts)
    if origin is list:
        if not parts[0].isdigit():
            return False
        args = typing.get_args(ann)
        return _annotation_has_path(args[0] if args else Any, parts[1:])
    if origin is dict or ann is Any:  # free-form mappings (module entries): any key, checked later
        return True
    return False


def _model_has_path(model: type[BaseModel], parts: list[str]) -> bool:
    field = model.model_fields.get(parts[0])
    if field is None:
        return False
    return _annotation_has_path(field.annotation, parts[1:])


def apply_overrides(raw: dict[str, Any], overrides: list[str], file: Path | str) -> dict[str, Any]:
    """Set dotted keys (``initial.velocity_body=[0,0,0.2,0,0,0]``, list items by index:
    ``control.modules.3.lookahead=4``) in a raw scenario mapping."""
    out = copy.deepcopy(raw)
    for text in overrides:
        key, value = parse_override(text)
        parts = key.split(".")
        if not all(parts) or not _model_has_path(ScenarioConfig, parts):
            raise ConfigError("no such scenario key (from --set)", file, key)
        node: Any = out
        for i, p in enumerate(parts):
            last = i == len(parts) - 1
            if isinstance(node, list):
                idx = int(p)
                if idx >= len(node):
                    raise ConfigError(f"index {idx} out of range: the list has {len(node)} entries (from --set)",
                                      file, ".".join(parts[:i + 1]))
                if last:
                    node[idx] = value
                else:
                    if not isinstance(node[idx], (dict, list)):
                        node[idx] = {}
                    node = node[idx]
            else:
                if last:
                    node[p] = value
                else:
                    nxt = parts[i + 1]
                    if not isinstance(node.get(p), (dict, list)) or (isinstance(node.get(p), list) and not nxt.isdigit()):
                        if nxt.isdigit():
                            raise ConfigError("no such list entry in the scenario (from --set)", file,
                                              ".".join(parts[:i + 2]))
                        node[p] = {}
                    node = node[p]
    return out


class Scenario:
    """A loaded scenario: the validated file plus its resolved vehicle and world."""

    def __init__(self, config: ScenarioConfig, vehicle: VehicleConfig, world: WorldConfig,
                 file: Path | None, sensors: list[SensorConfig] | None = None) -> None:
        self.config = config
        self.vehicle = vehicle
        self.world = world
        self.file = file
        self.sensors = sensors or []  #: validated sensor entries, each with its final name

    @property
    def label(self) -> str:
        return str(self.file) if self.file else "<scenario>"

    def resolved(self) -> dict[str, Any]:
        """The scenario with everything resolved (vehicle and world inline, defaults filled in)."""
        d = self.config.model_dump(mode="json")
        d["vehicle"] = self.vehicle.model_dump(mode="json", exclude_none=True)
        d["vehicle"].pop("base", None)
        d["world"] = self.world.model_dump(mode="json")
        d["sensors"] = [c.model_dump(mode="json", exclude_none=True) for c in self.sensors]
        return d


def load_scenario_dict(raw: dict[str, Any], file: Path | None = None,
                       overrides: list[str] | None = None) -> Scenario:
    """Validate a raw scenario mapping (``file`` labels errors and anchors relative paths)."""
    label: Path | str = file if file is not None else "<scenario>"
    folder = file.parent if file is not None else Path.cwd()
    raw = apply_overrides(raw, overrides or [], label)
    try:
        cfg = ScenarioConfig.model_validate(raw)
    except ValidationError as e:
        raise config_error(e, label, data=raw) from None
    vehicle = load_vehicle(cfg.vehicle, folder, file_label=label)
    world = load_world(cfg.world, folder, label)
    _check_against_vehicle(cfg, vehicle, label)
    sensors = _load_sensors(cfg, vehicle, label)
    return Scenario(cfg, vehicle, world, file, sensors)


def load_scenario(path: str | Path, overrides: list[str] | None = None) -> Scenario:
    """Load a scenario file (a path, or the name of a shipped scenario) with ``--set`` overrides."""
    p = Path(path)
    if not p.is_file() and not p.suffix and "/" not in str(path):
        shipped = data_dir("scenarios") / f"{path}.yaml"
        if shipped.is_file():
            p = shipped
    p = p.resolve() if p.is_file() else p
    return load_scenario_dict(read_yaml(p), p, overrides)


def _load_sensors(cfg: ScenarioConfig, vehicle: VehicleConfig, label: Path | str) -> list[SensorConfig]:
    """Validate each ``sensors:`` entry with its type's model; name unnamed ones after their type."""
    from bulletrov.sensors.registry import SENSOR_TYPES

    out: list[SensorConfig] = []
    names: set[str] = set()
    dt = cfg.simulation.dt
    for i, raw in enumerate(cfg.sensors):
        key = f"sensors.{i}"
        if not isinstance(raw, dict):
            raise ConfigError("expected a mapping with a 'type'", label, key)
        kind = raw.get("type")
        if kind not in SENSOR_TYPES:
            raise ConfigError(f"unknown sensor type {excerpt(kind)} (known: {', '.join(sorted(SENSOR_TYPES))})", label,
                              f"{key}.type")
        try:
            sc = SENSOR_TYPES[kind].Config.model_validate(raw)
        except ValidationError as e:
            raise config_error(e, label, key, data=raw) from None
        steps_per_period(sc.rate, dt, label, f"{key}.rate")
        if isinstance(sc.mount, str) and sc.mount not in vehicle.mounts:
            raise ConfigError(f"vehicle {vehicle.name} has no mount {excerpt(sc.mount)} (has: "
                              f"{', '.join(sorted(vehicle.mounts)) or 'none'})", label, f"{key}.mount")
        name = sc.name or kind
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


def _check_against_vehicle(cfg: ScenarioConfig, vehicle: VehicleConfig, label: Path | str) -> None:
    if cfg.output.topics and cfg.control is None:
        raise ConfigError("topics are recorded from the control bus: the scenario has no control section",
                          label, "output.topics")
    n = vehicle.thrusters.count
    if cfg.inputs.rpm is not None and len(cfg.inputs.rpm) != n:
        raise ConfigError(f"{len(cfg.inputs.rpm)} values for {n} thrusters of {vehicle.name}", label, "inputs.rpm")
    for i, e in enumerate(cfg.inputs.schedule):
        if e.rpm is not None and len(e.rpm) != n:
            raise ConfigError(f"{len(e.rpm)} values for {n} thrusters of {vehicle.name}", label,
                              f"inputs.schedule.{i}.rpm")
