"""``--set`` / ``--vary`` / ``overrides=``: dotted keys into a raw scenario mapping, checked against the format."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

from bulletrov.config.scenario import ScenarioConfig
from bulletrov.errors import ConfigError, excerpt
from bulletrov.fields import did_you_mean, keys_at, types_at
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


def apply_overrides(raw: dict[str, Any], overrides: list[str | tuple[str, Any]], file: Path | str) -> dict[str, Any]:
    """Set dotted keys (``initial.velocity_body=[0,0,0.2,0,0,0]``, list items by index:
    ``control.modules.3.lookahead=4``) in a raw scenario mapping; an override is ``KEY=VALUE`` text (a
    YAML value) or a ``(key, value)`` pair of Python values (the step API's ``overrides=``)."""
    out = copy.deepcopy(raw)
    for text in overrides:
        key, value = (text[0].strip(), text[1]) if isinstance(text, tuple) else parse_override(text)
        parts = key.split(".")
        if not all(parts) or not types_at(ScenarioConfig, parts):  # (free-form mappings: checked later)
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
