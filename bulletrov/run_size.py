"""How big a run a scenario file asks for, read before anything heavy is imported.

``bulletrov run`` uses this to choose interpreted kernels for a short run (:mod:`bulletrov._jit`). The file
is read with the project's loader (parsed once: :mod:`bulletrov.yamlio`) and the ``--set`` overrides applied
to a copy unchecked: the choice affects speed only, and the loader reports any mistake afterwards.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

#: below this many vehicle-steps interpreted kernels win (0.3 ms a step; compiled 10 us, after 0.6 s to load)
INTERPRETED_MAX_STEPS = 1000
#: sensors whose per-pixel kernels are slow interpreted (an image is 10^5 pixels)
IMAGING_SENSORS = frozenset({"camera", "depth_camera", "sonar"})
DEFAULT_DT, DEFAULT_DURATION = 0.01, 30.0  #: [s] simulation.dt, .duration when not given (as SimulationConfig)


@dataclass(frozen=True)
class RunSize:
    """What a scenario file asks for: physics steps, vehicles, and whether any sensor renders images."""

    steps: int
    vehicles: int
    imaging: bool

    @property
    def short(self) -> bool:
        """Whether interpreted kernels finish it sooner than compiled ones (load time included)."""
        return not self.imaging and self.steps * self.vehicles <= INTERPRETED_MAX_STEPS


def _set(raw: Any, parts: list[str], value: Any) -> Any:
    """``raw`` with the dotted key ``parts`` set to ``value`` (the containers along the path copied)."""
    if not parts:
        return value
    head, rest = parts[0], parts[1:]
    if isinstance(raw, list):
        out: Any = list(raw)
        out[int(head)] = _set(out[int(head)], rest, value)
        return out
    out = dict(raw) if isinstance(raw, dict) else {}
    out[head] = _set(out.get(head, {}), rest, value)
    return out


def run_size(scenario: str | Path, overrides: list[str]) -> RunSize | None:
    """The size of a scenario's run with ``KEY=VALUE`` overrides; None when it cannot be read this simply."""
    from bulletrov.resources import scenario_file
    from bulletrov.yamlio import loads, read_mapping

    try:
        raw: Any = read_mapping(scenario_file(scenario), "scenario file")
        for text in overrides:
            key, value = text.split("=", 1)
            raw = _set(raw, key.strip().split("."), loads(value) if value.strip() else "")
        sim = raw.get("simulation") or {}
        dt, duration = float(sim.get("dt", DEFAULT_DT)), float(sim.get("duration", DEFAULT_DURATION))
        vehicles = raw.get("vehicles")
        entries = vehicles if isinstance(vehicles, list) else [raw]
        sensors = [s for e in entries if isinstance(e, dict) and isinstance(e.get("sensors"), list)
                   for s in e["sensors"]]
        imaging = any(isinstance(s, dict) and s.get("type") in IMAGING_SENSORS for s in sensors)
        return RunSize(steps=int(round(duration / dt)), vehicles=max(len(entries), 1), imaging=imaging)
    except Exception:  # noqa: BLE001 - anything odd: no guess (compiled kernels, the loader checks)
        return None
