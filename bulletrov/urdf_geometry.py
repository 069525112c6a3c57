"""Collision geometry of a vehicle URDF (its root link's boxes): hull extent for the free surface,
corners for tests and contact checks. Reads the file only; knows nothing of the vehicle model."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from bulletrov.frames import quat_from_euler, quat_to_rotation


def collision_box_corners(path: str | Path) -> np.ndarray:
    """(8 k, 3) corners of the root link's <collision> boxes in the FLU link frame [m]."""
    link = ET.parse(path).getroot().find("link")
    assert link is not None
    corners = []
    for col in link.findall("collision"):
        box = col.find("geometry/box")
        if box is None:
            continue
        size = np.array([float(v) for v in box.get("size", "0 0 0").split()])
        origin = col.find("origin")
        xyz = np.array([float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()])
        rpy = [float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()]
        r = quat_to_rotation(quat_from_euler(rpy[0], rpy[1], rpy[2]))
        for sx in (-0.5, 0.5):
            for sy in (-0.5, 0.5):
                for sz in (-0.5, 0.5):
                    corners.append(xyz + r @ (size * np.array([sx, sy, sz])))
    return np.array(corners)


def hull_extent(path: str | Path) -> tuple[float, float]:
    """(depth of the lowest point below the CO [m], vertical extent [m]) of the root link's collision
    boxes, body FRD with the vehicle level; (0, 0) when the URDF has none or cannot be read."""
    try:
        corners = collision_box_corners(path)
    except (OSError, ET.ParseError, AssertionError):
        return 0.0, 0.0
    if len(corners) == 0:
        return 0.0, 0.0
    z_down = -corners[:, 2]  # FLU z is up
    return float(z_down.max()), float(z_down.max() - z_down.min())


def hull_box_frd(path: str | Path) -> tuple[np.ndarray, np.ndarray] | None:
    """(lowest, highest corner) [m], body FRD at the CO, of the axis-aligned box holding the root link's
    collision boxes: the hull as a sensor mounted inside it sees it (an open frame's envelope too);
    None when the URDF has no collision boxes or cannot be read."""
    try:
        corners = collision_box_corners(path)
    except (OSError, ET.ParseError, AssertionError):
        return None
    if len(corners) == 0:
        return None
    frd = corners * np.array([1.0, -1.0, -1.0])  # FLU -> FRD
    return frd.min(axis=0), frd.max(axis=0)
