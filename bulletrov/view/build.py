"""Building a :class:`~bulletrov.view.server.Viewer`: from a finished run folder (:func:`replay`) or
from a scenario about to run (:func:`live`, with the observers that feed it)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from bulletrov.errors import ConfigError
from bulletrov.view import geometry as geo
from bulletrov.view.run_data import VehicleDesc, describe, load_run
from bulletrov.view.scene import MeshPart, vehicle_parts, world_parts
from bulletrov.view.server import FrameStore, Samples, VehicleSpec, Viewer
from bulletrov.world.config import WorldConfig
from bulletrov.world.seabed import Seabed


def _seabed(world: WorldConfig, where: str | Path) -> Seabed:
    try:
        return Seabed.from_config(world.seabed)
    except ValueError as e:
        raise ConfigError(str(e), where, "world.seabed.heightmap") from None


def _mount(desc: VehicleDesc, sensor: dict[str, Any]) -> tuple[np.ndarray, np.ndarray] | None:
    m = desc.mounts.get(str(sensor.get("mount"))) if sensor.get("mount") else None
    if m is None:
        return None
    return geo.mount_pose_flu(m.get("position", [0, 0, 0]), m.get("euler_deg", [0, 0, 0]))


def _stores(desc: VehicleDesc) -> list[FrameStore]:
    out = []
    for s in desc.sensors:
        kind = {"camera": "camera", "depth_camera": "camera", "sonar": "sonar"}.get(str(s.get("type")))
        if kind is not None:
            out.append(FrameStore(str(s.get("name") or s.get("type")), kind, _mount(desc, s), dict(s)))
    return out


def _parts(urdf: Path, cache: dict[Path, list[MeshPart]]) -> list[MeshPart]:
    if urdf not in cache:
        cache[urdf] = vehicle_parts(urdf) if urdf.is_file() else []
    return cache[urdf]


def replay(folder: str | Path, host: str = "127.0.0.1", port: int = 8080) -> Viewer:
    """The view of the finished run folder ``folder`` (ConfigError when it is not one)."""
    run = load_run(folder)
    where = Path(folder) / "scenario.resolved.yaml"
    seabed = _seabed(run.world, where)
    cache: dict[Path, list[MeshPart]] = {}
    specs = []
    for v in run.vehicles:
        tr = v.track
        desc = VehicleDesc(v.name, v.urdf, v.mounts, [f.config for f in v.frames])
        stores = _stores(desc)
        for fs, frames in zip(stores, v.frames):
            for t, f in zip(frames.times, frames.files):
                fs.add(float(t), f)
        spec = VehicleSpec(v.name, _parts(v.urdf, cache), Samples.of(tr.t, tr.p_ned, tr.q_ned_frd, tr.nu, tr.rpm),
                           stores, list(map(float, v.contacts_t)), v.contacts_ned.tolist())
        specs.append(spec)
    title = f"bulletrov: {Path(folder).resolve().name}"
    return Viewer(world_parts(run.world, seabed), specs, seabed if seabed.kind != "none" else None, title, host=host,
                  port=port, t_end=run.t_end, dt_row=run.dt_row)


def live(scenario: Any, host: str = "127.0.0.1", port: int = 8080) -> tuple[Viewer, dict[str, Any]]:
    """The view of ``scenario`` (a loaded Scenario or FleetScenario) while it runs, and the observer
    of each vehicle (by name) that feeds it."""
    from bulletrov.view.live import LiveObserver

    world, descs = describe(scenario.resolved(), scenario.label)
    seabed = _seabed(world, scenario.label)
    cache: dict[Path, list[MeshPart]] = {}
    specs = []
    for d in descs:
        specs.append(VehicleSpec(d.name, _parts(d.urdf, cache), Samples(0), _stores(d)))  # sized on_start
    dt = float(scenario.config.simulation.dt)
    rate = scenario.config.output.rate
    dt_row = 1.0 / float(rate) if rate else dt
    title = f"bulletrov: {scenario.file.name if scenario.file else 'scenario'} (live)"
    viewer = Viewer(world_parts(world, seabed), specs, seabed if seabed.kind != "none" else None, title, host=host,
                    port=port, live=True, t_end=0.0, dt_row=max(dt, dt_row))
    return viewer, {s.name: LiveObserver(viewer, s) for s in specs}

