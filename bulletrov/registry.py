"""Registries of component classes by the scenario's ``type:`` name (:data:`ENGINES`, :data:`SENSORS`,
:data:`MODULES`, :data:`ACTUATORS`) for the catalog step (:mod:`bulletrov.config.catalog`).

Built-ins are named by ``"module:Class"`` path and imported when first asked for, so this module
imports nothing of bulletrov above :mod:`bulletrov.errors` and :mod:`bulletrov.fields`; plug-ins
(``FILE.py:Class``, ``package.module:Class``) are imported and checked when a scenario loads, every
failure a one-line :class:`~bulletrov.errors.ConfigError`. A new built-in is one line in its table below.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from pathlib import Path
from typing import Any, Iterator, Mapping

from pydantic import BaseModel

from bulletrov.errors import ConfigError, excerpt
from bulletrov.fields import did_you_mean


def import_path(path: str) -> Any:
    """The object named by ``"package.module:Name"``."""
    module, _, name = path.partition(":")
    return getattr(importlib.import_module(module), name)


class Registry:
    """Classes of one kind by type name.

    Parameters
    ----------
    kind
        What a name names, for messages: ``"sensor type"``, ``"module type"``, ``"engine"``.
    base
        ``"module:Class"`` of the class every entry subclasses (imported when first needed).
    builtins
        Type name -> ``"module:Class"`` of the built-in classes.
    schema
        The class attribute holding the pydantic model of an entry's keys (``"Config"``, ``"Params"``),
        declared on ``base``; None when entries have none.
    plugins
        Types ``FILE.py:Class`` and ``package.module:Class`` are allowed.
    """

    def __init__(self, kind: str, base: str, builtins: Mapping[str, str], schema: str | None = None,
                 plugins: bool = False) -> None:
        self.kind = kind
        self._base_path = base
        self._paths = dict(builtins)
        self._classes: dict[str, type] = {}
        self._schema = schema
        self.plugins = plugins

    # -- names ---------------------------------------------------------------------------------------
    def names(self) -> list[str]:
        """Every registered name, sorted."""
        return sorted({*self._paths, *self._classes})

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and (name in self._paths or name in self._classes)

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    # -- classes -------------------------------------------------------------------------------------
    @property
    def base(self) -> type:
        """The class every entry subclasses."""
        cls: type = import_path(self._base_path)
        return cls

    def register(self, cls: type, name: str | None = None) -> type:
        """Add ``cls`` as ``name`` (default: its ``type_name``); returns ``cls`` (usable as a decorator).
        TypeError for a name already taken by another class or a class not derived from :attr:`base`."""
        name = name or getattr(cls, "type_name", "")
        if not isinstance(name, str) or not name or ":" in name:
            raise TypeError(f"{cls.__name__}: a {self.kind} needs a name without ':' (its type_name)")
        if not (isinstance(cls, type) and issubclass(cls, self.base)):
            raise TypeError(f"{cls!r} is not a subclass of {self._base_path}")
        if name in self and self[name] is not cls:
            raise TypeError(f"{self.kind} {name!r} is already registered")
        self._classes[name] = cls
        return cls

    def __getitem__(self, name: str) -> type:
        """The class registered as ``name`` (KeyError for an unknown name)."""
        cls = self._classes.get(name)
        if cls is None:
            cls = import_path(self._paths[name])
            self._classes[name] = cls
        return cls

    def schema(self, cls: type) -> type[BaseModel] | None:
        """The pydantic model of an entry of ``cls`` (None: the kind or the class has none)."""
        model: type[BaseModel] | None = getattr(cls, self._schema) if self._schema is not None else None
        return model

    def unknown(self, name: Any) -> str:
        """The message for a type that is not registered: the closest known name, then all of them."""
        hint = did_you_mean(name, set(self.names())) if isinstance(name, str) else ""
        plug = "; or FILE.py:Class" if self.plugins else ""
        return f"unknown {self.kind} {excerpt(name)}{hint} (known: {', '.join(self.names())}{plug})"

    def resolve(self, name: Any, file: Path | str, key: str, base_dir: Path | None = None) -> type:
        """The class of a scenario's ``type:`` value: a registered name, or (where allowed) a plug-in
        imported from ``FILE.py:Class`` relative to ``base_dir`` or ``package.module:Class``."""
        if name in self:
            return self[name]
        if self.plugins and isinstance(name, str) and ":" in name:
            return load_plugin(name, base_dir, file, key, self.base)
        raise ConfigError(self.unknown(name), file, key)


def load_plugin(spec: str, base_dir: Path | None, file: Path | str, key: str, base: type) -> type:
    """The subclass of ``base`` named by ``spec`` (``FILE.py:Class`` or ``package.module:Class``); a
    ConfigError (one line) for every way it can fail."""
    where, cls_name = spec.rsplit(":", 1)
    try:
        if where.endswith(".py"):
            path = Path(where).expanduser()
            path = path if path.is_absolute() or base_dir is None else (base_dir / path)
            if not path.is_file():
                raise ConfigError(f"plug-in file not found: {path}", file, key)
            mod_name = f"bulletrov_plugin_{abs(hash(str(path.resolve())))}"
            loader_spec = importlib.util.spec_from_file_location(mod_name, path)
            assert loader_spec is not None and loader_spec.loader is not None
            module = importlib.util.module_from_spec(loader_spec)
            sys.modules[mod_name] = module
            loader_spec.loader.exec_module(module)
        else:
            module = importlib.import_module(where)
    except ConfigError:
        raise
    except Exception as e:  # the user's code failed to import: say so in one line
        raise ConfigError(f"cannot import plug-in {spec!r}: {type(e).__name__}: {e}", file, key) from None
    cls = getattr(module, cls_name, None)
    if cls is None:
        raise ConfigError(f"plug-in {spec!r}: no class {cls_name!r} in {where}", file, key)
    if not (isinstance(cls, type) and issubclass(cls, base)):
        raise ConfigError(f"plug-in {spec!r} is not a subclass of {base.__module__}.{base.__name__}", file, key)
    return cls


ENGINES = Registry("engine", "bulletrov.engines.base:Engine", {
    "bullet": "bulletrov.engines.bullet:BulletEngine",
    "reference": "bulletrov.engines.reference:ReferenceEngine",
})

SENSORS = Registry("sensor type", "bulletrov.sensors.base:Sensor", {
    "pose": "bulletrov.sensors.pose:PoseSensor",
    "velocity": "bulletrov.sensors.velocity:VelocitySensor",
    "depth": "bulletrov.sensors.depth:DepthSensor",
    "imu": "bulletrov.sensors.imu:ImuSensor",
    "dvl": "bulletrov.sensors.dvl:DvlSensor",
    "altimeter": "bulletrov.sensors.altimeter:AltimeterSensor",
    "heading": "bulletrov.sensors.heading:HeadingSensor",
    "usbl": "bulletrov.sensors.usbl:UsblSensor",
    "camera": "bulletrov.sensors.camera:CameraSensor",
    "depth_camera": "bulletrov.sensors.camera:DepthCameraSensor",
    "sonar": "bulletrov.sensors.sonar:SonarSensor",
}, schema="Config")

MODULES = Registry("module type", "bulletrov.control.module:Module", {
    "planner": "bulletrov.control.planners:PathPlanner",
    "waypoint_publisher": "bulletrov.control.planners:WaypointPublisher",
    "los_a": "bulletrov.control.guidance:LosA",
    "los_b": "bulletrov.control.guidance:LosB",
    "dp": "bulletrov.control.controllers:DpController",
    "path_controller": "bulletrov.control.controllers:PathController",
    "ekf": "bulletrov.control.estimators:Ekf",
    "follow": "bulletrov.control.formation:FollowController",
    "pilot": "bulletrov.control.ardusub:Pilot",
    "ardusub": "bulletrov.control.ardusub:ArduSub",
}, schema="Params", plugins=True)

ACTUATORS = Registry("actuator type", "bulletrov.actuators.base:Actuator", {
    "tether": "bulletrov.actuators.tether:Tether",
}, schema="Params", plugins=True)
