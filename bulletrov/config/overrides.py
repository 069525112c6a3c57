"""``--set`` / ``--vary`` / ``overrides=``: dotted keys into a raw scenario mapping, checked against the format."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any, Union

from pydantic import AliasChoices, BaseModel

from bulletrov.config.scenario import ScenarioConfig
from bulletrov.errors import ConfigError, excerpt
from bulletrov.fields import did_you_mean, keys_at
from bulletrov.yamlio import loads


def parse_override(text: str) -> tuple[str, Any]:
    """``KEY=VALUE`` with a dotted key and a YAML value."""
    if "=" not in text:
        raise ConfigError(f"expected KEY=VALUE, got {excerpt(text)}", "command line", "--set")
    key, value = text.split("=", 1)
    key = key.strip()
    if not key:
        raise ConfigError(f"expected KEY=VALUE with a scenario key before '=', got {excerpt(text)}", "command line",
                          "--set")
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
    if field is None:  # a key with alternative names (``inputs.command`` for ``inputs.rpm``)
        field = next((f for f in model.model_fields.values() if isinstance(f.validation_alias, AliasChoices)
                      and parts[0] in f.validation_alias.choices), None)
    if field is None:
        return False
    return _annotation_has_path(field.annotation, parts[1:])


def apply_overrides(raw: dict[str, Any], overrides: list[str | tuple[str, Any]], file: Path | str) -> dict[str, Any]:
    """Set dotted keys (``initial.velocity_body=[0,0,0.2,0,0,0]``, list items by index:
    ``control.modules.3.lookahead=4``) in a raw scenario mapping; an override is ``KEY=VALUE`` text (a
    YAML value) or a ``(key, value)`` pair of Python values (the step API's ``overrides=``)."""
    out = copy.deepcopy(raw)
    for text in overrides:
        key, value = (text[0].strip(), text[1]) if isinstance(text, tuple) else parse_override(text)
        parts = key.split(".")
        if not all(parts) or not _model_has_path(ScenarioConfig, parts):
            hint = ""
            for i in range(len(parts) if all(parts) else 0):  # the first key that is not there
                known = keys_at(ScenarioConfig, parts[:i])
                if known and parts[i] not in known:
                    hint = did_you_mean(parts[i], known)
                    break
            raise ConfigError(f"no such scenario key (from an override){hint}", file, key)
        node: Any = out
        for i, p in enumerate(parts):
            last = i == len(parts) - 1
            if isinstance(node, list):
                idx = int(p)
                if idx >= len(node):
                    raise ConfigError(f"index {idx} out of range: the list has {len(node)} entries (from an override)",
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
                            raise ConfigError("no such list entry in the scenario (from an override)", file,
                                              ".".join(parts[:i + 2]))
                        node[p] = {}
                    node = node[p]
    return out
