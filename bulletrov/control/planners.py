"""Path planner modules: a planner publishing the whole path, and the waypoint publisher of LOS A."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from bulletrov.control import paths
from bulletrov.control.messages import PathMsg, WaypointPair
from bulletrov.control.module import Module, ModuleContext
from bulletrov.errors import ConfigError

SHAPES = ("straight", "sine", "lawn_mower", "spiral", "waypoints")


def make_path(spec: dict[str, Any], start_ned: np.ndarray, heading: float, base_dir: Path | None = None) -> np.ndarray:
    """Waypoints (n, 3) of a path spec (``type`` one of SHAPES, the shape's keys, ``smoothing``)."""
    kind = spec.get("type")
    spacing = float(spec.get("spacing", 2.0))
    depth = spec.get("depth")
    start = np.array(start_ned, dtype=float)
    if depth is not None:
        start[2] = float(depth)
    if kind == "straight":
        end = spec.get("to_ned")
        wp = paths.straight(start, heading, float(spec.get("length", 50.0)), spacing,
                            np.array(end, dtype=float) if end is not None else None)
    elif kind == "sine":
        wp = paths.sine(start, heading, float(spec.get("length", 60.0)), float(spec.get("amplitude", 5.0)),
                        float(spec.get("wavelength", 30.0)), spacing)
    elif kind == "lawn_mower":
        wp = paths.lawn_mower(start, heading, float(spec.get("length", 40.0)), float(spec.get("width", 10.0)),
                              int(spec.get("legs", 4)))
    elif kind == "spiral":
        wp = paths.spiral(start, heading, float(spec.get("radius", 10.0)), float(spec.get("turns", 2.0)),
                          float(spec.get("depth_change", 5.0)), spacing)
    elif kind == "waypoints":
        if "points" in spec:
            wp = np.array(spec["points"], dtype=float)
        else:
            f = Path(str(spec["file"]))
            f = f if f.is_absolute() or base_dir is None else base_dir / f
            wp = np.loadtxt(f, delimiter=",", ndmin=2, comments="#")
            if wp.shape[1] == 2:
                wp = np.column_stack([wp, np.full(len(wp), start[2])])
    else:
        raise ValueError(f"unknown path type {kind!r}")
    smoothing = spec.get("smoothing", "none")
    if smoothing == "hermite":
        wp = paths.hermite(wp, spacing)
    elif smoothing == "arc":
        wp = paths.line_and_arc(wp, float(spec.get("turn_radius", 5.0)), min(spacing, 1.0))
    return wp


def check_path_spec(spec: Any, file: str, key: str, base_dir: Path | None) -> None:
    """ConfigError for a path spec that cannot produce waypoints."""
    if not isinstance(spec, dict) or spec.get("type") not in SHAPES:
        raise ConfigError(f"expected a mapping with type one of {', '.join(SHAPES)}", file, f"{key}.type")
    if spec.get("smoothing", "none") not in ("none", "hermite", "arc"):
        raise ConfigError("smoothing is none, hermite or arc (line-and-arc, with turn_radius)", file,
                          f"{key}.smoothing")
    if spec["type"] == "waypoints":
        if "points" not in spec and "file" not in spec:
            raise ConfigError("waypoints need 'points' or 'file' (CSV of north,east[,down])", file, key)
        if "file" in spec:
            f = Path(str(spec["file"]))
            f = f if f.is_absolute() or base_dir is None else base_dir / f
            if not f.is_file():
                raise ConfigError(f"waypoint file not found: {f}", file, f"{key}.file")
    try:
        wp = make_path(spec, np.zeros(3), 0.0, base_dir)
    except (ValueError, TypeError, KeyError) as e:
        raise ConfigError(f"bad path: {e}", file, key) from None
    if wp.ndim != 2 or wp.shape[1] != 3 or len(wp) < 2 or not np.all(np.isfinite(wp)):
        raise ConfigError("a path needs at least 2 waypoints of north, east, down", file, key)


class PathPlanner(Module):
    """Publishes the whole path (straight, sine, lawn mower, spiral or a waypoint list) from the
    vehicle's initial position along its initial heading."""

    type_name = "planner"
    stage = 10
    inputs: dict[str, str] = {}
    outputs = {"path": "path"}

    def __init__(self, name: str, params: dict[str, Any], context: ModuleContext) -> None:
        super().__init__(name, params, context)
        ini = context.start
        self.waypoints = make_path(params["path"], ini.p_ned, ini.yaw, context.extras.get("base_dir"))

    def step(self, t: float, inputs: dict[str, Any]) -> dict[str, Any]:
        return {"path": PathMsg(self.waypoints)}


class WaypointPublisher(Module):
    """The thesis' WPpublisher: the active waypoint pair, switching when the vehicle is inside the
    circle of acceptance of the next waypoint (eq. 4.22, with R^2)."""

    type_name = "waypoint_publisher"
    stage = 15
    inputs = {"path": "path", "nav": "nav/truth"}
    outputs = {"waypoints": "waypoints"}

    def __init__(self, name: str, params: dict[str, Any], context: ModuleContext) -> None:
        super().__init__(name, params, context)
        self.radius = float(params.get("acceptance_radius", 2.0))
        self.k = 1

    def step(self, t: float, inputs: dict[str, Any]) -> dict[str, Any]:
        path, nav = inputs.get("path"), inputs.get("nav")
        if path is None or nav is None:
            return {}
        wp = path.waypoints
        while self.k < len(wp) - 1 and math.hypot(*(wp[self.k, :2] - nav.p_ned[:2])) <= self.radius:
            self.k += 1
        return {"waypoints": WaypointPair(wp[self.k - 1], wp[self.k], self.k, self.k == len(wp) - 1, wp)}
