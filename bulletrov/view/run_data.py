"""What a finished run folder holds, read for the view: its world, each vehicle's track and
attitude, thruster RPM, camera and sonar frames, contact points.

A run folder of one vehicle is ``DIR/{scenario.resolved.yaml, timeseries.csv, contacts.csv,
camera/NAME.csv, sensors/sonar/NAME.csv}``; a run of several has ``DIR/scenario.resolved.yaml`` (its
``vehicles:`` list) and one such folder per vehicle, ``DIR/NAME/``. The resolved scenario names the
world and the vehicle files that were used (paths made absolute when the run was written).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from bulletrov.errors import ConfigError
from bulletrov.world.config import WorldConfig

RESOLVED = "scenario.resolved.yaml"
STATE_COLUMNS = ("t", "north", "east", "down", "roll", "pitch", "yaw", "u", "v", "w", "p", "q", "r")
QUAT_COLUMNS = ("q_w", "q_x", "q_y", "q_z")


@dataclass
class Frames:
    """The image files of one camera or sonar: their times [s] and paths (time order)."""

    name: str
    kind: str  #: camera | sonar
    times: np.ndarray
    files: list[Path]
    mount: str | None = None
    config: dict[str, Any] = field(default_factory=dict)  #: the sensor's resolved keys (fov_deg, width, ...)


@dataclass
class Track:
    """One vehicle's recorded motion: every timeseries row (t, NED pose, body velocities, RPM)."""

    t: np.ndarray  #: (n,) [s]
    p_ned: np.ndarray  #: (n, 3) CO position [m]
    euler: np.ndarray  #: (n, 3) roll, pitch, yaw [rad]
    q_ned_frd: np.ndarray  #: (n, 4) attitude (w, x, y, z)
    nu: np.ndarray  #: (n, 6) u v w [m/s], p q r [rad/s]
    rpm: np.ndarray  #: (n, thrusters)


@dataclass
class VehicleData:
    name: str
    urdf: Path
    mounts: dict[str, dict[str, Any]]
    track: Track
    frames: list[Frames]
    contacts_ned: np.ndarray  #: (k, 3) contact points [m]
    contacts_t: np.ndarray  #: (k,) [s]
    contact_bodies: list[str]  #: the other body of each contact point


@dataclass
class RunData:
    folder: Path
    world: WorldConfig
    vehicles: list[VehicleData]

    @property
    def t_end(self) -> float:
        return max((float(v.track.t[-1]) for v in self.vehicles if len(v.track.t)), default=0.0)

    @property
    def dt_row(self) -> float:
        """The smallest period between two rows of any vehicle [s] (the slider's step)."""
        steps = [float(np.min(np.diff(v.track.t))) for v in self.vehicles if len(v.track.t) > 1]
        return min(steps) if steps else 0.1


def _read_yaml(path: Path) -> dict[str, Any]:
    from bulletrov.yamlio import read_mapping

    return read_mapping(path, "resolved scenario")


def read_timeseries(path: Path) -> Track:
    """A vehicle's ``timeseries.csv`` (the columns DESIGN.md names, the quaternion q_w..q_z)."""
    if not path.is_file():
        raise ConfigError("no timeseries.csv: not a finished run folder", path)
    with path.open() as f:
        header = f.readline().strip().split(",")
    missing = [c for c in STATE_COLUMNS if c not in header]
    if missing:
        raise ConfigError(f"missing column {missing[0]!r}", path)
    try:
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as e:
        raise ConfigError(f"not a table of numbers: {e}", path) from None
    if data.shape[0] == 0:
        raise ConfigError("has no rows", path)
    col = {name: i for i, name in enumerate(header)}
    t = data[:, col["t"]]
    euler = data[:, [col["roll"], col["pitch"], col["yaw"]]]
    if all(c in col for c in QUAT_COLUMNS):
        q = data[:, [col[c] for c in QUAT_COLUMNS]]
    else:  # older folders: the attitude from the Euler angles
        q = np.array([_quat_from_euler(*e) for e in euler])
    rpm_cols = sorted((c for c in header if c.startswith("rpm_")), key=lambda c: int(c.split("_")[1]))
    return Track(t=t, p_ned=data[:, [col["north"], col["east"], col["down"]]], euler=euler, q_ned_frd=q,
                 nu=data[:, [col[c] for c in ("u", "v", "w", "p", "q", "r")]],
                 rpm=data[:, [col[c] for c in rpm_cols]] if rpm_cols else np.zeros((len(t), 0)))


def _quat_from_euler(roll: float, pitch: float, yaw: float) -> np.ndarray:
    from bulletrov.view.geometry import rotation_from_euler_deg, rotation_to_wxyz

    return rotation_to_wxyz(rotation_from_euler_deg(np.degrees([roll, pitch, yaw])))


def _read_index(path: Path, file_column: str) -> tuple[np.ndarray, list[Path]]:
    times, files = [], []
    with path.open(newline="") as f:
        for row in csv.DictReader(f):
            try:
                times.append(float(row["t"]))
            except (KeyError, TypeError, ValueError):
                continue
            files.append(path.parent / str(row.get(file_column) or ""))
    return np.asarray(times, dtype=float), files


def _frames(folder: Path, sensors: list[dict[str, Any]]) -> list[Frames]:
    out = []
    for s in sensors:
        kind, name = s.get("type"), str(s.get("name") or s.get("type"))
        if kind in ("camera", "depth_camera"):
            index, column, what = folder / "camera" / f"{name}.csv", "file", "camera"
        elif kind == "sonar":
            index, column, what = folder / "sensors" / "sonar" / f"{name}.csv", "png", "sonar"
        else:
            continue
        if not index.is_file():
            continue
        times, files = _read_index(index, column)
        keep = [i for i, p in enumerate(files) if p.suffix.lower() == ".png"]
        out.append(Frames(name, what, times[keep], [files[i] for i in keep], s.get("mount"), dict(s)))
    return out


def _contacts(folder: Path, me: str) -> tuple[np.ndarray, np.ndarray, list[str]]:
    path = folder / "contacts.csv"
    pts, times, bodies = [], [], []
    if path.is_file():
        with path.open(newline="") as f:
            for row in csv.DictReader(f):
                try:
                    pts.append([float(row["north"]), float(row["east"]), float(row["down"])])
                    times.append(float(row["t"]))
                except (KeyError, TypeError, ValueError):
                    continue
                bodies.append(str(row.get("other_body") or row.get("body_b") or ""))
    return np.asarray(pts, dtype=float).reshape(-1, 3), np.asarray(times, dtype=float), bodies


@dataclass
class VehicleDesc:
    """A vehicle as the resolved scenario describes it: name, URDF, sensor mounts and sensors."""

    name: str
    urdf: Path
    mounts: dict[str, dict[str, Any]]
    sensors: list[dict[str, Any]]


def describe(raw: dict[str, Any], where: str | Path) -> tuple[WorldConfig, list[VehicleDesc]]:
    """The world and the vehicles of a resolved scenario (``scenario.resolved.yaml``, or
    ``Scenario.resolved()`` of a loaded one; one vehicle or several)."""
    try:
        world = WorldConfig.model_validate(raw.get("world") or {"name": "open_water"})
    except Exception as e:  # noqa: BLE001 - pydantic's error, as one line
        raise ConfigError(f"the world does not validate: {str(e).splitlines()[0]}", where, "world") from None
    members = raw.get("vehicles") or [{"name": (raw.get("vehicle") or {}).get("name", "rov"), **raw}]
    out = []
    for k, m in enumerate(members):
        spec = m.get("vehicle")
        if not isinstance(spec, dict) or "urdf" not in spec:
            raise ConfigError("the vehicle has no urdf", where, f"vehicles[{k}].vehicle.urdf" if raw.get("vehicles")
                              else "vehicle.urdf")
        mounts = {str(n): dict(v) if isinstance(v, dict) else {"position": list(v.position), "euler_deg": list(v.euler_deg)}
                  for n, v in (spec.get("mounts") or {}).items()}
        out.append(VehicleDesc(str(m.get("name")), Path(str(spec["urdf"])), mounts, list(m.get("sensors") or [])))
    return world, out


def load_run(folder: str | Path) -> RunData:
    """The run folder ``folder`` (one vehicle or several). Raises ConfigError (one line naming the
    file) when it is not a finished run folder."""
    root = Path(folder)
    if not root.is_dir():
        raise ConfigError("no such run folder", root)
    resolved = root / RESOLVED
    if not resolved.is_file():
        raise ConfigError(f"no {RESOLVED}: not a bulletrov run folder", root)
    raw = _read_yaml(resolved)
    world, descs = describe(raw, resolved)
    several = bool(raw.get("vehicles"))
    vehicles = []
    for d in descs:
        folder_v = root / d.name if several else root
        pts, times, bodies = _contacts(folder_v, d.name)
        vehicles.append(VehicleData(name=d.name, urdf=d.urdf, mounts=d.mounts,
                                    track=read_timeseries(folder_v / "timeseries.csv"),
                                    frames=_frames(folder_v, d.sensors), contacts_ned=pts, contacts_t=times,
                                    contact_bodies=bodies))
    return RunData(root, world, vehicles)
