"""Message objects from the field dicts of :mod:`bulletrov.ros.convert`: rospy (genpy) classes for the
live node, rosbags dataclasses for bags written without ROS.

Field names are matched exactly, then case-insensitively (ROS 2's CameraInfo spells ``K`` as ``k``);
stamps are float seconds, split here; a ROS 1 header's ``seq`` is left 0 (rospy overwrites it).
"""

from __future__ import annotations

import importlib
from typing import Any, Callable

import numpy as np

from bulletrov.ros.convert import Fields
from bulletrov.ros.wire import ros1_definitions, split_stamp


def _lookup(fields: Fields, name: str) -> Any:
    if name in fields:
        return fields[name]
    low = {k.lower(): v for k, v in fields.items()}
    return low.get(name.lower(), None)


# -- rospy -----------------------------------------------------------------------------------------------
class RospyBuilder:
    """rospy messages: ``build("nav_msgs/Odometry", fields)`` (each type's slots planned once)."""

    def __init__(self) -> None:
        import genpy

        self._classes: dict[str, type] = {}
        self._plans: dict[str, list[tuple[str, Callable[[Any], Any] | None]]] = {}
        self._time = genpy.Time

    def message_class(self, type_name: str) -> type:
        cls = self._classes.get(type_name)
        if cls is None:
            package, name = type_name.split("/")
            try:
                cls = getattr(importlib.import_module(f"{package}.msg"), name)
            except (ImportError, AttributeError):  # (gazebo_msgs without Gazebo): from bulletrov's definition
                from genpy.dynamic import generate_dynamic

                known = ros1_definitions().get(type_name)
                if known is None:
                    raise
                generated = generate_dynamic(type_name, known["full_text"])  # (its parts too)
                for name, part in generated.items():
                    if name.split("/")[0] == package:
                        self._classes.setdefault(name, part)
                cls = generated[type_name]
            self._classes[type_name] = cls
        return cls

    def _plan(self, type_name: str) -> list[tuple[str, Callable[[Any], Any] | None]]:
        plan = self._plans.get(type_name)
        if plan is None:
            cls = self.message_class(type_name)
            plan = [(slot, self._converter(slot_type)) for slot, slot_type in zip(cls.__slots__, cls._slot_types)]
            self._plans[type_name] = plan
        return plan

    def _converter(self, slot_type: str) -> Callable[[Any], Any] | None:
        base = slot_type.split("[")[0]
        if base in ("time", "duration"):
            return lambda v: self._time(*split_stamp(v))
        if "/" in base or base == "Header":
            sub = "std_msgs/Header" if base == "Header" else base
            if slot_type.endswith("]"):
                return lambda v: [self.build(sub, x) for x in v]
            return lambda v: self.build(sub, v)
        if slot_type.endswith("]") and base != "uint8":
            return list
        return None

    def build(self, type_name: str, fields: Fields) -> Any:
        get = fields.get
        kwargs = {}
        for slot, convert in self._plan(type_name):
            value = get(slot)
            if value is not None:
                kwargs[slot] = value if convert is None else convert(value)
        return self.message_class(type_name)(**kwargs)


# -- rosbags ---------------------------------------------------------------------------------------------
def ros1_typestore() -> Any:
    """The ROS 1 (Noetic) type store of rosbags, with tf2_msgs/TFMessage added."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC)
    if "tf2_msgs/msg/TFMessage" not in store.fielddefs:
        store.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", "tf2_msgs/msg/TFMessage"))
    _register_contacts(store)
    return store


def ros2_typestore() -> Any:
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    _register_contacts(store)
    return store


#: gazebo_msgs (ROS 1 noetic and ROS 2 alike, without comments), which rosbags' stores lack
CONTACT_MSGS = {
    "gazebo_msgs/msg/ContactState": "string info\nstring collision1_name\nstring collision2_name\n"
                                    "geometry_msgs/Wrench[] wrenches\ngeometry_msgs/Wrench total_wrench\n"
                                    "geometry_msgs/Vector3[] contact_positions\n"
                                    "geometry_msgs/Vector3[] contact_normals\nfloat64[] depths\n",
    "gazebo_msgs/msg/ContactsState": "std_msgs/Header header\ngazebo_msgs/ContactState[] states\n",
}


def _register_contacts(store: Any) -> None:
    from rosbags.typesys import get_types_from_msg

    for name, text in CONTACT_MSGS.items():
        if name not in store.fielddefs:
            store.register(get_types_from_msg(text, name))


_NUMPY_TYPES = {"float64": np.float64, "float32": np.float32, "uint8": np.uint8, "int8": np.int8,
                "uint16": np.uint16, "int16": np.int16, "uint32": np.uint32, "int32": np.int32,
                "uint64": np.uint64, "int64": np.int64}


class RosbagsBuilder:
    """rosbags messages of a type store: ``build("nav_msgs/Odometry", fields)``."""

    def __init__(self, store: Any) -> None:
        from rosbags.typesys.store import Nodetype

        self.store = store
        self._nodetype = Nodetype

    @staticmethod
    def full_name(type_name: str) -> str:
        package, name = type_name.split("/")[0], type_name.split("/")[-1]
        return f"{package}/msg/{name}"

    def build(self, type_name: str, fields: Fields) -> Any:
        return self._build(self.full_name(type_name), fields)

    def _build(self, full: str, fields: Fields) -> Any:
        cls = self.store.types[full]
        if full == "builtin_interfaces/msg/Time":
            sec, nsec = split_stamp(fields if isinstance(fields, (int, float)) else 0.0)
            return cls(sec=sec, nanosec=nsec)
        kwargs = {}
        for name, (node, detail) in self.store.fielddefs[full][1]:
            kwargs[name] = self._value(node, detail, _lookup(fields, name) if isinstance(fields, dict) else None)
        return cls(**kwargs)

    def _value(self, node: Any, detail: Any, value: Any) -> Any:
        nt = self._nodetype
        if node == nt.BASE:
            kind = detail[0]
            if kind == "string":
                return "" if value is None else str(value)
            if kind == "bool":
                return bool(value)
            if value is None:
                return 0.0 if kind.startswith("float") else 0
            return float(value) if kind.startswith("float") else int(value)
        if node == nt.NAME:
            return self._build(detail, value if value is not None else {})
        (inner_node, inner), length = detail
        if inner_node == nt.BASE:
            dtype = _NUMPY_TYPES.get(inner[0])
            if dtype is not None:
                if value is None:
                    return np.zeros(length, dtype=dtype)
                if isinstance(value, (bytes, bytearray)):
                    return np.frombuffer(value, dtype=np.uint8).copy()
                return np.asarray(value, dtype=dtype)
            return [self._value(inner_node, inner, v) for v in (value or [])]
        return [self._value(inner_node, inner, v) for v in (value or [])]

