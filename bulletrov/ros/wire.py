"""The ROS 1 wire format (TCPROS and ROS 1 bags) of the field dicts of :mod:`bulletrov.ros.convert`,
without ROS: one serialising function per message type, generated once from its definition (genpy's full
text, in ``ros1_msgdefs.json``), fixed-size runs of numbers packed by one :class:`struct.Struct` each;
genpy's bytes for the same values (tested against genpy where ROS is installed).

A missing field takes its type's default; ``time`` and ``duration`` fields are float seconds, rounded to
the nanosecond; ``uint8[]`` takes bytes (or numbers); the top-level header's ``seq`` is the argument ``seq``.
"""

from __future__ import annotations

import functools
import json
import re
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

Fields = dict[str, Any]
Serializer = Callable[[Fields, int], bytes]

_SEPARATOR = "=" * 80
#: struct codes of ROS 1 primitives (little-endian on the wire)
_CODES = {"bool": "B", "int8": "b", "uint8": "B", "byte": "b", "char": "B", "int16": "h", "uint16": "H",
          "int32": "i", "uint32": "I", "int64": "q", "uint64": "Q", "float32": "f", "float64": "d"}
_NUMPY = {"b": "<i1", "B": "<u1", "h": "<i2", "H": "<u2", "i": "<i4", "I": "<u4", "q": "<i8", "Q": "<u8",
          "f": "<f4", "d": "<f8"}
_FIELD = re.compile(r"^([A-Za-z][\w/]*)(\[(\d*)\])?\s+([A-Za-z]\w*)$")
_STRING_CONSTANT = re.compile(r"^string\s+\w+\s*=")


@functools.cache
def ros1_definitions() -> dict[str, dict[str, str]]:
    """The ROS 1 (Noetic) definitions of the types a run sends (genpy's): ``{type: {full_text, md5sum}}``."""
    return json.loads((Path(__file__).parent / "ros1_msgdefs.json").read_text())


@dataclass(frozen=True)
class Field:
    """One field of a message definition: ``type`` a primitive, ``time``, ``duration``, ``string`` or a
    full message name; ``length`` None (a scalar), -1 (a variable-length array) or the fixed length."""

    type: str
    name: str
    length: int | None


def parse_definitions(full_text: str, type_name: str) -> dict[str, list[Field]]:
    """The fields of ``type_name`` and of every type its full text defines (``MSG: pkg/Name`` sections)."""
    out: dict[str, list[Field]] = {}
    for i, section in enumerate(full_text.split(_SEPARATOR)):
        lines = section.strip("\n").splitlines()
        name = type_name
        if i > 0:
            head = lines.pop(0).strip()
            if not head.startswith("MSG: "):
                raise ValueError(f"{type_name}: a definition section starts with {head!r}")
            name = head[5:].strip()
        package = name.split("/")[0]
        fields = []
        for line in lines:
            if _STRING_CONSTANT.match(line.strip()):
                continue
            code = line.split("#")[0].strip()
            if not code or "=" in code:  # (a comment, a constant)
                continue
            m = _FIELD.match(" ".join(code.split()))
            if m is None:
                raise ValueError(f"{name}: cannot read the field line {line!r}")
            base, bracket, size, field = m.groups()
            if base == "Header":
                base = "std_msgs/Header"
            elif base not in _CODES and base not in ("string", "time", "duration") and "/" not in base:
                base = f"{package}/{base}"
            fields.append(Field(base, field, None if bracket is None else (int(size) if size else -1)))
        out[name] = fields
    return out


def split_stamp(t: float) -> tuple[int, int]:
    """(seconds, nanoseconds in [0, 1e9)) of a time or a duration [s], rounded to the nanosecond."""
    ns = int(round(float(t) * 1e9))
    return ns // 1_000_000_000, ns % 1_000_000_000


_U32 = struct.Struct("<I")


def _string(value: Any) -> bytes:
    b = value.encode() if isinstance(value, str) else bytes(value)
    return _U32.pack(len(b)) + b


def _array(code: str) -> Callable[[Any], bytes]:
    """A variable-length array of a primitive: its length, then its elements."""
    dtype = _NUMPY[code]

    def pack(values: Any) -> bytes:
        if code in "bB" and isinstance(values, (bytes, bytearray, memoryview)):
            data = bytes(values)
        else:
            data = np.asarray(values, dtype=dtype).tobytes()
        return _U32.pack(len(data) // np.dtype(dtype).itemsize) + data

    return pack


_EMPTY: Fields = {}


class _Generator:
    """Writes the source of one type's serialising function (fixed-size runs packed at once)."""

    def __init__(self, types: dict[str, list[Field]], namespace: dict[str, Any]) -> None:
        self.types = types
        self.ns = namespace
        self.lines: list[str] = []
        self.run: list[tuple[str, str]] = []
        self.counter = 0

    def var(self) -> str:
        self.counter += 1
        return f"v{self.counter}"

    def flush(self, indent: str) -> None:
        if not self.run:
            return
        fmt = "<" + "".join(code for code, _ in self.run)
        name = f"S{len(self.ns)}"
        self.ns[name] = struct.Struct(fmt)
        self.lines.append(f"{indent}out.append({name}.pack({', '.join(e for _, e in self.run)}))")
        self.run = []

    def message(self, type_name: str, src: str, indent: str, top: bool) -> None:
        """Inline the fields of the dict ``src`` (a variable name) of ``type_name``."""
        if type_name not in self.types:
            raise ValueError(f"no definition of {type_name}")
        self.fields(self.types[type_name], src, indent, top)

    def fields(self, fields: list[Field], src: str, indent: str, top: bool) -> None:
        for i, f in enumerate(fields):
            get = f"{src}.get({f.name!r})"
            if f.length is None:
                self.scalar(f, get, src, indent, top and i == 0)
            else:
                self.array(f, get, indent)

    def scalar(self, f: Field, get: str, src: str, indent: str, first: bool) -> None:
        if f.type in _CODES:
            self.run.append((_CODES[f.type], f"{src}.get({f.name!r}, 0)"))  # (not "or 0": -0.0)
        elif f.type in ("time", "duration"):
            v = self.var()  # (an assignment: the run goes on)
            self.lines.append(f"{indent}{v} = stamp({get} or 0.0)")
            self.run += [("I" if f.type == "time" else "i", f"{v}[0]"), ("I" if f.type == "time" else "i", f"{v}[1]")]
        elif f.type == "string":
            self.flush(indent)
            self.lines.append(f"{indent}out.append(string({get} or ''))")
        else:
            v = self.var()
            self.lines.append(f"{indent}{v} = {get} or EMPTY")
            if first and f.type == "std_msgs/Header" and f.name == "header":  # the publisher's numbering
                self.run.append(("I", "seq"))
                self.fields([g for g in self.types[f.type] if g.name != "seq"], v, indent, False)
            else:
                self.message(f.type, v, indent, False)

    def array(self, f: Field, get: str, indent: str) -> None:
        v = self.var()
        if f.type in _CODES and f.length == -1:
            key = f"A{_CODES[f.type]}"
            self.ns.setdefault(key, _array(_CODES[f.type]))
            self.flush(indent)
            self.lines.append(f"{indent}out.append({key}({get} or ()))")
            return
        if f.type in _CODES:  # fixed length: part of the run, its length checked
            self.lines.append(f"{indent}{v} = {get}")
            self.lines.append(f"{indent}if {v} is None: {v} = ZEROS{f.length}")
            self.ns[f"ZEROS{f.length}"] = (0,) * f.length
            self.lines.append(f"{indent}elif len({v}) != {f.length}: raise ValueError("
                              f"'{f.name}: expected {f.length} values, got %d' % len({v}))")
            self.run.append((f"{f.length}{_CODES[f.type]}", f"*{v}"))
            return
        self.flush(indent)
        self.lines.append(f"{indent}{v} = {get} or ()")
        if f.length == -1:
            self.lines.append(f"{indent}out.append(U32.pack(len({v})))")
        else:
            self.lines.append(f"{indent}if len({v}) != {f.length}: raise ValueError('{f.name}: expected {f.length}')")
        e = self.var()
        self.lines.append(f"{indent}for {e} in {v}:")
        if f.type == "string":
            self.lines.append(f"{indent}    out.append(string({e}))")
        elif f.type in ("time", "duration"):
            self.lines.append(f"{indent}    out.append({f.type.upper()}.pack(*stamp({e})))")
        else:
            inner = _Generator(self.types, self.ns)
            inner.counter = self.counter + 1000
            inner.message(f.type, e, indent + "    ", False)
            inner.flush(indent + "    ")
            self.lines += inner.lines
            self.counter = inner.counter


class Ros1Wire:
    """ROS 1 serialisers of the types in ``definitions`` (default: :func:`ros1_definitions`)."""

    def __init__(self, definitions: dict[str, dict[str, str]] | None = None) -> None:
        self.definitions = ros1_definitions() if definitions is None else definitions
        self._serializers: dict[str, Serializer] = {}

    def md5sum(self, type_name: str) -> str:
        return self.definitions[type_name]["md5sum"]

    def full_text(self, type_name: str) -> str:
        return self.definitions[type_name]["full_text"]

    def serializer(self, type_name: str) -> Serializer:
        """``serialize(fields, seq=0) -> bytes`` of one message of ``type_name`` (no length prefix)."""
        fn = self._serializers.get(type_name)
        if fn is None:
            if type_name not in self.definitions:
                raise KeyError(f"no ROS 1 definition of {type_name} in ros1_msgdefs.json")
            fn = self._serializers[type_name] = compile_serializer(self.full_text(type_name), type_name)
        return fn

    def serialize(self, type_name: str, fields: Fields, seq: int = 0) -> bytes:
        return self.serializer(type_name)(fields, seq)


def compile_serializer(full_text: str, type_name: str) -> Serializer:
    """The serialising function of ``type_name`` given its genpy full text."""
    ns: dict[str, Any] = {"EMPTY": _EMPTY, "U32": _U32, "string": _string, "stamp": split_stamp,
                          "TIME": struct.Struct("<II"), "DURATION": struct.Struct("<ii")}
    gen = _Generator(parse_definitions(full_text, type_name), ns)
    gen.message(type_name, "f", "    ", True)
    gen.flush("    ")
    src = "def serialize(f, seq=0):\n    out = []\n" + "\n".join(gen.lines) + "\n    return b''.join(out)\n"
    exec(compile(src, f"<ros1 serializer of {type_name}>", "exec"), ns)
    fn = ns["serialize"]
    fn.source = src  # type: ignore[attr-defined]
    return fn  # type: ignore[no-any-return]
