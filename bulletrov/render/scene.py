"""The scene a renderer draws, read from the Bullet world: one :class:`Part` per visual shape of every
body (its mesh in the body's frame, colour, texture, acoustic reflectivity), the seabed as a mesh at the
full resolution of its heightmap, and each body's pose read from the engine when a frame is drawn.

Engine glue (PyBullet); the meshes come from :mod:`bulletrov.render.meshes`.
"""

from __future__ import annotations

import math
import sys
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Iterator

import numpy as np
from bulletrov._pybullet import pb

from bulletrov.frames import quat_from_xyzw, quat_to_rotation
from bulletrov.render import meshes
from bulletrov.render.meshes import Mesh
from bulletrov.world.seabed import Seabed

if TYPE_CHECKING:
    from bulletrov.engines.base import RenderWorld

#: acoustic reflectivity (Lambertian coefficient, 0..1) of bodies the world file does not give one for
DEFAULT_REFLECTIVITY = 0.5


@dataclass
class Part:
    """One visual shape: its mesh in the frame of its body's link, drawn with the link's pose."""

    body: int
    link: int  #: -1 for the base
    mesh: Mesh
    local: np.ndarray  #: (4, 4) visual frame in the link frame (ENU / FLU)
    rgba: tuple[float, float, float, float]
    texture: str | None = None  #: image file tiled over the part
    reflectivity: float = DEFAULT_REFLECTIVITY
    static: bool = True  #: the body never moves (mass 0): its pose is read once
    #: bounding sphere in the part's frame (centre, radius [m]), for culling what is out of view
    bounds: tuple[np.ndarray, float] = field(default=(np.zeros(3), math.inf))

    def __post_init__(self) -> None:
        if not math.isfinite(self.bounds[1]):
            self.bounds = self.mesh.bounding_sphere()


@dataclass
class Scene:
    """Every part of the world and how to pose it (see the module docstring)."""

    client: int
    parts: list[Part] = field(default_factory=list)
    #: the link frame of each body's base in its inertial frame: Bullet reports the base pose of the
    #: centre of mass, the visual shapes are placed relative to the link frame
    _inertial: dict[int, np.ndarray] = field(default_factory=dict)

    def link_pose(self, body: int, link: int) -> np.ndarray:
        """(4, 4) pose of a body's link frame (the base for -1) in world ENU now."""
        c = self.client
        if link < 0:
            pos, orn = pb.getBasePositionAndOrientation(body, physicsClientId=c)
            inertial = self._inertial.get(body)
            if inertial is None:
                info = pb.getDynamicsInfo(body, -1, physicsClientId=c)
                inertial = self._inertial[body] = np.linalg.inv(transform(info[3], info[4]))
            return transform(pos, orn) @ inertial
        st = pb.getLinkState(body, link, physicsClientId=c)
        return transform(st[4], st[5])  # the link frame (URDF), not the inertial frame

    def pose(self, part: Part) -> np.ndarray:
        """(4, 4) model matrix of ``part`` in world ENU now."""
        return self.link_pose(part.body, part.link) @ part.local


def transform(pos: Any, orn_xyzw: Any) -> np.ndarray:
    """(4, 4) homogeneous transform of a PyBullet position and xyzw quaternion."""
    m = np.eye(4)
    m[:3, :3] = quat_to_rotation(quat_from_xyzw(np.asarray(orn_xyzw, dtype=float)))
    m[:3, 3] = pos
    return m


def _mesh_of(geom: int, dims: tuple, filename: bytes, scale_warned: list[str]) -> Mesh | None:
    if geom == pb.GEOM_BOX:
        return meshes.box(np.asarray(dims[:3]))
    if geom == pb.GEOM_SPHERE:
        return meshes.sphere(float(dims[0]))
    if geom in (pb.GEOM_CYLINDER, pb.GEOM_CAPSULE):
        return meshes.cylinder(float(dims[1]), float(dims[0]))
    if geom == pb.GEOM_PLANE:
        return meshes.plane()
    if geom == pb.GEOM_MESH and filename:
        name = filename.decode(errors="replace")
        if name.lower().endswith(".obj"):
            try:
                return meshes.load_obj(name, dims[:3])
            except ValueError as e:
                scale_warned.append(str(e))
                return None
        scale_warned.append(f"mesh format not drawn by the GL renderer: {name}")
    return None


def terrain(seabed: Seabed, texture_size: float = 1.0) -> list[Mesh]:
    """The seabed in world ENU at the full resolution of its heightmap (a flat bottom: 20 x 20 tiles),
    in tiles of 16 x 16 cells."""
    if seabed.kind == "none":
        return []
    (n0, e0), (n1, e1) = seabed.bounds_ne
    if seabed.kind == "heightmap":
        assert seabed.depths is not None
        rows, cols = seabed.depths.shape
        north = seabed.north_max - np.arange(rows) * seabed.resolution
        east = seabed.east_min + np.arange(cols) * seabed.resolution
        depth = seabed.depths
    else:
        north, east = np.linspace(n1, n0, 21), np.linspace(e0, e1, 21)
        depth = np.full((21, 21), seabed.flat_depth)
    nn, ee = np.meshgrid(north, east, indexing="ij")
    return meshes.tiles(len(north), len(east), ee, nn, -depth, texture_size, tile=16 if seabed.kind == "heightmap" else 4)


def build_scene(client: int, seabed: Seabed | None = None, seabed_body: int | None = None,
                seabed_texture: str | None = None, texture_size: float = 4.0,
                reflectivity: dict[int, float] | None = None) -> Scene:
    """Every body of the Bullet world ``client``: the seabed body drawn as :func:`terrain`, the others
    from their visual shapes (boxes, spheres, cylinders, planes, .obj meshes)."""
    scene = Scene(client)
    problems: list[str] = []
    refl = reflectivity or {}
    for k in range(pb.getNumBodies(physicsClientId=client)):
        body = pb.getBodyUniqueId(k, physicsClientId=client)
        static = pb.getDynamicsInfo(body, -1, physicsClientId=client)[0] == 0.0
        r = refl.get(body, DEFAULT_REFLECTIVITY)
        if body == seabed_body and seabed is not None:
            # the terrain is in world coordinates: undo the body's pose
            pos, orn = pb.getBasePositionAndOrientation(body, physicsClientId=client)
            local = np.linalg.inv(transform(pos, orn))
            rgba = pb.getVisualShapeData(body, physicsClientId=client)[0][7]
            for mesh in terrain(seabed, float(texture_size)):
                scene.parts.append(Part(body, -1, mesh, local, tuple(rgba), seabed_texture, r, True))
            continue
        for vis in pb.getVisualShapeData(body, physicsClientId=client):
            _, link, geom, dims, filename, lpos, lorn, rgba = vis[:8]
            mesh = _mesh_of(geom, dims, filename, problems)
            if mesh is None:
                continue
            scene.parts.append(Part(body, link, mesh, transform(lpos, lorn), tuple(rgba), None, r,
                                    static and link < 0))
    for p in sorted(set(problems)):
        print(f"bulletrov: {p}", file=sys.stderr)
    return scene


def scene_of_world(render: "RenderWorld") -> Scene:
    """The :class:`Scene` of a vehicle's Bullet world (:meth:`~bulletrov.engines.base.Engine.render_world`:
    its seabed from the world description at full resolution, every body as Bullet holds it, the vehicle
    included)."""
    world = render.world
    sc = world.seabed if world is not None else None
    seabed_body = next((b for b, n in render.world_bodies.items() if n == "seabed"), None)
    return build_scene(render.client, render.seabed, seabed_body, sc.texture if sc is not None else None,
                       float(sc.texture_size) if sc is not None else 4.0, dict(render.reflectivity))


@contextmanager
def hidden_from_tiny(client: int, body: int | None) -> Iterator[None]:
    """While in the block, TinyRenderer does not draw ``body`` (its visual shapes transparent: TinyRenderer
    skips a shape of alpha 0); their colours are put back after it, as they were."""
    if body is None:
        yield
        return
    shapes = pb.getVisualShapeData(body, physicsClientId=client)
    index: dict[int, int] = {}
    entries = []
    for vis in shapes:  # (shape index within its link, link, rgba)
        link = vis[1]
        entries.append((index.get(link, 0), link, vis[7]))
        index[link] = index.get(link, 0) + 1
    for i, link, rgba in entries:
        pb.changeVisualShape(body, link, shapeIndex=i, rgbaColor=[*rgba[:3], 0.0], physicsClientId=client)
    try:
        yield
    finally:
        for i, link, rgba in entries:
            pb.changeVisualShape(body, link, shapeIndex=i, rgbaColor=list(rgba), physicsClientId=client)
