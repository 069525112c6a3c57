"""Path planner modules: a planner publishing the whole path, and the waypoint publisher of LOS A."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from bulletrov.control import paths
from bulletrov.control.messages import PathMsg, WaypointPair
from bulletrov.control.module import Module, ModuleContext
from bulletrov.control.params import PathSpec, PlannerParams, WaypointPublisherParams
from bulletrov.errors import ConfigError


def make_path(spec: PathSpec, start_ned: np.ndarray, heading: float, base_dir: Path | None = None) -> np.ndarray:
    """Waypoints (n, 3) of a path spec, from the start point along the heading [rad]."""
    start = np.array(start_ned, dtype=float)
    if spec.depth is not None:
        start[2] = spec.depth
    kind, spacing = spec.type, spec.spacing
    if kind == "straight":
        end = np.array(spec.to_ned, dtype=float) if spec.to_ned is not None else None
        length = float(np.linalg.norm(end - start)) if end is not None else (spec.length or 50.0)
        wp = paths.straight(start, heading, length, _spacing(spec, length), end)
    elif kind == "sine":
        length = spec.length or 60.0
        wp = paths.sine(start, heading, length, spec.amplitude, spec.wavelength, _spacing(spec, length))
    elif kind == "lawn_mower":
        wp = paths.lawn_mower(start, heading, spec.length or 40.0, spec.width, spec.legs)
    elif kind == "spiral":
        arc = 2.0 * math.pi * spec.radius * spec.turns
        wp = paths.spiral(start, heading, spec.radius, spec.turns, spec.depth_change, _spacing(spec, arc))
    else:  # waypoints
        if spec.points is not None:
            wp = np.array(spec.points, dtype=float)
        else:
            wp = np.loadtxt(_waypoint_file(spec, base_dir), delimiter=",", ndmin=2, comments="#")
        if wp.ndim == 2 and wp.shape[1] == 2:
            wp = np.column_stack([wp, np.full(len(wp), start[2])])
    if spec.smoothing == "hermite":
        wp = paths.hermite(wp, spacing)
    elif spec.smoothing == "arc":
        wp = paths.line_and_arc(wp, spec.turn_radius, min(spacing, 1.0))
    return wp


def _spacing(spec: PathSpec, extent: float) -> float:
    """The spacing [m] that gives ``count`` waypoints over ``extent`` [m] (the shapes' own measure:
    the length along the heading, or the arc), else ``spacing``."""
    return extent / (spec.count - 1) if spec.count is not None else spec.spacing


def _waypoint_file(spec: PathSpec, base_dir: Path | None) -> Path:
    f = Path(str(spec.file))
    return f if f.is_absolute() or base_dir is None else base_dir / f


def check_path_spec(spec: PathSpec, file: str, key: str, base_dir: Path | None) -> None:
    """ConfigError for a (validated) path spec that cannot produce waypoints."""
    if spec.type == "waypoints" and spec.points is None and not _waypoint_file(spec, base_dir).is_file():
        raise ConfigError(f"waypoint file not found: {_waypoint_file(spec, base_dir)}", file, f"{key}.file")
    try:
        wp = make_path(spec, np.zeros(3), 0.0, base_dir)
    except (ValueError, TypeError) as e:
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
    Params = PlannerParams

    @classmethod
    def check_settings(cls, settings: Any, file: str, key: str, base_dir: Path | None) -> None:
        check_path_spec(settings.path, file, f"{key}.path", base_dir)

    def __init__(self, name: str, params: dict[str, Any], context: ModuleContext) -> None:
        super().__init__(name, params, context)
        ini = context.start
        self.waypoints = make_path(self.settings.path, ini.p_ned, ini.yaw, context.base_dir)

    def step(self, t: float, inputs: dict[str, Any]) -> dict[str, Any]:
        return {"path": PathMsg(self.waypoints)}


class WaypointPublisher(Module):
    """The thesis' WPpublisher: the active waypoint pair, switching when the vehicle is inside the
    circle of acceptance of the next waypoint (eq. 4.22, with R^2)."""

    type_name = "waypoint_publisher"
    stage = 15
    inputs = {"path": "path", "nav": "nav/truth"}
    outputs = {"waypoints": "waypoints"}
    Params = WaypointPublisherParams

    def __init__(self, name: str, params: dict[str, Any], context: ModuleContext) -> None:
        super().__init__(name, params, context)
        self.radius = self.settings.acceptance_radius
        self.k = 1

    def step(self, t: float, inputs: dict[str, Any]) -> dict[str, Any]:
        path, nav = inputs.get("path"), inputs.get("nav")
        if path is None or nav is None:
            return {}
        wp = path.waypoints
        while self.k < len(wp) - 1 and math.hypot(*(wp[self.k, :2] - nav.p_ned[:2])) <= self.radius:
            self.k += 1
        return {"waypoints": WaypointPair(wp[self.k - 1], wp[self.k], self.k, self.k == len(wp) - 1, wp)}
