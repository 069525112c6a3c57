"""The meshes the view draws: the world as its world file describes it and each vehicle's URDF geometry.

The static bodies (obstacles, rocks, pipelines) are built exactly as a run builds them
(:func:`bulletrov.world.bullet.build_world`, in a PyBullet DIRECT client of its own, so the seeded rocks
fall where they fell in the run) and read back as meshes (:mod:`bulletrov.render.scene`, the cameras'
own reading); the seabed is drawn from its heightmap by :func:`bulletrov.view.geometry.terrain_mesh`.
Every mesh is in the viewer's frame (world ENU) or, for a vehicle, in its body FLU frame at the CO.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bulletrov.view.geometry import flat_bottom_mesh, terrain_mesh
from bulletrov.world.config import WorldConfig
from bulletrov.world.seabed import Seabed

#: the sandy colour of the seabed [0..1 RGB] where the world file keeps the default white
SEABED_RGB = (0.76, 0.70, 0.55)


@dataclass(frozen=True)
class MeshPart:
    """One drawable mesh: vertices (n, 3) [m], faces (m, 3), colour RGB 0..1."""

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    rgb: tuple[float, float, float]


def _merged(name: str, parts: list[MeshPart]) -> MeshPart:
    verts, faces, base = [], [], 0
    for p in parts:
        verts.append(p.vertices)
        faces.append(p.faces + base)
        base += len(p.vertices)
    rgb = tuple(float(c) for c in np.mean([p.rgb for p in parts], axis=0))
    return MeshPart(name, np.vstack(verts).astype(np.float32), np.vstack(faces).astype(np.int32), rgb)  # type: ignore[arg-type]


def seabed_part(world: WorldConfig, seabed: Seabed) -> MeshPart | None:
    """The bottom as one mesh in the viewer's frame (None in open water)."""
    if seabed.kind == "heightmap":
        assert seabed.depths is not None
        verts, faces = terrain_mesh(seabed.depths, seabed.north_max, seabed.east_min, seabed.resolution)
    elif seabed.kind == "flat":
        verts, faces = flat_bottom_mesh(seabed.flat_depth, seabed.bounds_ne)
    else:
        return None
    color = world.seabed.color if world.seabed is not None else [1.0, 1.0, 1.0]
    rgb = SEABED_RGB if all(c >= 0.999 for c in color[:3]) else tuple(color[:3])
    return MeshPart("seabed", verts, faces, rgb)  # type: ignore[arg-type]


def _client():  # type: ignore[no-untyped-def]
    from bulletrov._pybullet import pb

    return pb, pb.connect(pb.DIRECT)


def _parts_of(pb, client: int, body: int, world_frame: bool) -> list[MeshPart]:  # type: ignore[no-untyped-def]
    """Meshes of ``body``'s visual shapes: in the world (world_frame) or in its base link frame."""
    from bulletrov.render.scene import Scene, _mesh_of

    scene = Scene(client)
    base = scene.link_pose(body, -1)
    to_base = np.eye(4) if world_frame else np.linalg.inv(base)
    out: list[MeshPart] = []
    problems: list[str] = []
    for k, vis in enumerate(pb.getVisualShapeData(body, physicsClientId=client)):
        _, link, geom, dims, filename, lpos, lorn, rgba = vis[:8]
        mesh = _mesh_of(geom, dims, filename, problems)
        if mesh is None:
            continue
        from bulletrov.render.scene import transform

        m = to_base @ scene.link_pose(body, link) @ transform(lpos, lorn)
        verts = mesh.vertices.astype(float) @ m[:3, :3].T + m[:3, 3]
        out.append(MeshPart(f"part_{k}", verts.astype(np.float32), mesh.indices.astype(np.int32),
                            (float(rgba[0]), float(rgba[1]), float(rgba[2]))))
    return out


def world_parts(world: WorldConfig, seabed: Seabed) -> list[MeshPart]:
    """Every static body of ``world`` in the viewer's frame: the seabed, obstacles (one mesh each), the
    rocks (one mesh), each pipeline."""
    from bulletrov.world.bullet import build_world

    out = []
    bottom = seabed_part(world, seabed)
    if bottom is not None:
        out.append(bottom)
    if not world.obstacles and world.rocks is None and not world.pipelines:
        return out
    pb, client = _client()
    try:
        groups: dict[str, list[MeshPart]] = {}
        for body, name in build_world(client, world, seabed).items():
            if name == "seabed":
                continue
            group = "rocks" if name.startswith("rock_") and world.rocks is not None else name
            groups.setdefault(group, []).extend(_parts_of(pb, client, body, world_frame=True))
        out += [_merged(name, parts) for name, parts in groups.items() if parts]
    finally:
        pb.disconnect(client)
    return out


def vehicle_parts(urdf: str | Path) -> list[MeshPart]:
    """The visual shapes of a vehicle's URDF in its body FLU frame at the CO (the URDF's link frame)."""
    pb, client = _client()
    try:
        body = pb.loadURDF(str(urdf), physicsClientId=client)
        return _parts_of(pb, client, body, world_frame=False)
    finally:
        pb.disconnect(client)
