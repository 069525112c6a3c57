"""PyBullet glue: build a world's seabed, obstacles, rocks and pipelines as static bodies (ENU)."""

from __future__ import annotations

import math

import numpy as np
from bulletrov._pybullet import pb

from bulletrov.frames import cross, ned_to_enu, quat_enu_flu_from_ned_frd, quat_from_euler, quat_to_xyzw, \
    rotation_to_quat
from bulletrov.world.config import WorldConfig
from bulletrov.world.seabed import Seabed

#: quaternion (xyzw) turning PyBullet's cylinder axis (z) onto the object's x axis (FLU)
_CYL_ALONG_X = (0.0, math.sqrt(0.5), 0.0, math.sqrt(0.5))


def _pose_enu(position_ned: np.ndarray, euler_rad: np.ndarray) -> tuple[tuple, tuple]:
    q = quat_enu_flu_from_ned_frd(quat_from_euler(float(euler_rad[0]), float(euler_rad[1]), float(euler_rad[2])))
    return tuple(ned_to_enu(np.asarray(position_ned, float))), tuple(quat_to_xyzw(q))


def _static(client: int, col: int, vis: int, pos: tuple, orn: tuple) -> int:
    return pb.createMultiBody(0.0, col, vis, basePosition=pos, baseOrientation=orn, physicsClientId=client)


def _rgba(color: list[float]) -> list[float]:
    return list(color) + [1.0] if len(color) == 3 else list(color)


def terrain_mesh(seabed: Seabed, spacing: float | None, center_enu: tuple[float, float, float],
                 texture_size: float) -> tuple[list, list, list, list]:
    """Vertices (body frame ENU), triangle indices, normals and texture coordinates of the rendered bottom.

    TinyRenderer's cost grows with the number of triangles and with their screen bounding boxes, so the
    bottom is drawn as a grid of modest triangles: a heightmap subsampled to about 70 x 70 vertices
    (or ``spacing``), a flat bottom as 20 x 20 tiles. Collisions use the full-resolution shape.
    """
    (n0, e0), (n1, e1) = seabed.bounds_ne
    if seabed.kind == "heightmap":
        assert seabed.depths is not None
        rows, cols = seabed.depths.shape
        step = max(1, int(round(spacing / seabed.resolution))) if spacing else max(1, math.ceil(max(rows, cols) / 70))
        ii = np.unique(np.r_[np.arange(0, rows, step), rows - 1])
        jj = np.unique(np.r_[np.arange(0, cols, step), cols - 1])
        north = seabed.north_max - ii * seabed.resolution
        east = seabed.east_min + jj * seabed.resolution
        depth = seabed.depths[np.ix_(ii, jj)]
    else:
        north = np.linspace(n1, n0, 21)
        east = np.linspace(e0, e1, 21)
        depth = np.full((21, 21), seabed.flat_depth)
    nn, ee = np.meshgrid(north, east, indexing="ij")
    up = -depth
    verts = np.column_stack([ee.ravel() - center_enu[0], nn.ravel() - center_enu[1], up.ravel() - center_enu[2]])
    gy, gx = np.gradient(up, north, east)  # d(up)/d(north), d(up)/d(east)
    normals = np.column_stack([-gx.ravel(), -gy.ravel(), np.ones(gx.size)])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    uvs = np.column_stack([ee.ravel() / texture_size, nn.ravel() / texture_size])
    r, c = nn.shape
    idx = []
    for i in range(r - 1):
        for j in range(c - 1):
            a = i * c + j
            # rows run north -> south: counter-clockwise seen from above is a, a+c, a+c+1 / a, a+c+1, a+1
            idx += [a, a + c, a + c + 1, a, a + c + 1, a + 1]
    return verts.tolist(), idx, normals.tolist(), uvs.tolist()


def build_seabed(client: int, seabed: Seabed, color: list[float], texture: str | None = None,
                 texture_size: float = 4.0, visual_spacing: float | None = None) -> int | None:
    """The bottom (a heightfield, or a 1 m thick box for a flat bottom) with a light visual mesh."""
    if seabed.kind == "none":
        return None
    if seabed.kind == "flat":
        h = 0.5 * min(seabed.extent, 1e5)
        col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[h, h, 0.5], physicsClientId=client)
        pos = (seabed.center_ne[1], seabed.center_ne[0], -seabed.flat_depth - 0.5)
        mesh_center = (pos[0], pos[1], pos[2])
    else:
        assert seabed.depths is not None
        up = np.flipud(-seabed.depths)  # Bullet's data: x (east) fastest, rows from the south
        rows, cols = seabed.depths.shape
        col = pb.createCollisionShape(pb.GEOM_HEIGHTFIELD, meshScale=[seabed.resolution, seabed.resolution, 1.0],
                                      heightfieldData=up.ravel().tolist(), numHeightfieldRows=cols,
                                      numHeightfieldColumns=rows, physicsClientId=client)
        # Bullet centres the heightfield between its lowest and highest point
        pos = (seabed.center_ne[1], seabed.center_ne[0], 0.5 * (float(up.min()) + float(up.max())))
        mesh_center = pos
    verts, idx, normals, uvs = terrain_mesh(seabed, visual_spacing, mesh_center, texture_size)
    vis = pb.createVisualShape(pb.GEOM_MESH, vertices=verts, indices=idx, normals=normals, uvs=uvs,
                               rgbaColor=_rgba(color), physicsClientId=client)
    body = _static(client, col, vis, pos, (0, 0, 0, 1))
    if texture:
        tex = pb.loadTexture(texture, physicsClientId=client)
        pb.changeVisualShape(body, -1, textureUniqueId=tex, rgbaColor=_rgba(color), physicsClientId=client)
    return body


def _shape(client: int, kind: str, color: list[float], **dims: object) -> tuple[int, int]:
    if kind == "box":
        he = [0.5 * float(s) for s in dims["size"]]  # type: ignore[union-attr]
        return (pb.createCollisionShape(pb.GEOM_BOX, halfExtents=he, physicsClientId=client),
                pb.createVisualShape(pb.GEOM_BOX, halfExtents=he, rgbaColor=_rgba(color), physicsClientId=client))
    if kind == "sphere":
        r = float(dims["radius"])  # type: ignore[arg-type]
        return (pb.createCollisionShape(pb.GEOM_SPHERE, radius=r, physicsClientId=client),
                pb.createVisualShape(pb.GEOM_SPHERE, radius=r, rgbaColor=_rgba(color), physicsClientId=client))
    if kind == "cylinder":
        r, ln = float(dims["radius"]), float(dims["length"])  # type: ignore[arg-type]
        return (pb.createCollisionShape(pb.GEOM_CYLINDER, radius=r, height=ln, collisionFrameOrientation=_CYL_ALONG_X,
                                        physicsClientId=client),
                pb.createVisualShape(pb.GEOM_CYLINDER, radius=r, length=ln, visualFrameOrientation=_CYL_ALONG_X,
                                     rgbaColor=_rgba(color), physicsClientId=client))
    s = float(dims.get("scale", 1.0))  # type: ignore[arg-type]
    f = str(dims["file"])
    return (pb.createCollisionShape(pb.GEOM_MESH, fileName=f, meshScale=[s, s, s], physicsClientId=client),
            pb.createVisualShape(pb.GEOM_MESH, fileName=f, meshScale=[s, s, s], rgbaColor=_rgba(color),
                                 physicsClientId=client))


def build_world(client: int, world: WorldConfig, seabed: Seabed,
                reflectivity: dict[int, float] | None = None) -> dict[int, str]:
    """Create every static body of ``world``; returns {body id: name} (for contact logs) and fills
    ``reflectivity`` (when given) with {body id: acoustic reflectivity}."""
    names: dict[int, str] = {}
    refl = reflectivity if reflectivity is not None else {}
    if world.seabed is not None:
        sc = world.seabed
        body = build_seabed(client, seabed, sc.color, sc.texture, sc.texture_size, sc.visual_spacing)
        if body is not None:
            names[body] = "seabed"
            refl[body] = float(sc.reflectivity)
    for i, ob in enumerate(world.obstacles):
        dims = ob.model_dump(exclude={"type", "position_ned", "euler_deg", "on_seabed", "color", "name",
                                      "reflectivity"})
        p = np.array(ob.position_ned, dtype=float)
        if ob.on_seabed:
            half = {"box": lambda: 0.5 * ob.size[2], "sphere": lambda: ob.radius,  # type: ignore[union-attr]
                    "cylinder": lambda: ob.radius, "mesh": lambda: 0.0}[ob.type]()  # type: ignore[union-attr]
            p[2] = float(seabed.depth_at(p[0], p[1])) - half
        pos, orn = _pose_enu(p, np.radians(ob.euler_deg))
        col, vis = _shape(client, ob.type, ob.color, **dims)
        body = _static(client, col, vis, pos, orn)
        names[body] = world.obstacle_name(i)
        refl[body] = float(ob.reflectivity)
    if world.rocks is not None and world.rocks.count > 0:
        rc = world.rocks
        rng = np.random.default_rng(rc.seed)
        (n0, e0), (n1, e1) = rc.area_ne
        for i in range(rc.count):
            n, e = rng.uniform(n0, n1), rng.uniform(e0, e1)
            r = rng.uniform(*rc.radius)
            d = float(seabed.depth_at(n, e))
            if not math.isfinite(d):
                continue
            shade = float(rng.uniform(0.8, 1.15))
            color = [min(1.0, c * shade) for c in rc.color[:3]]
            if i % 2 == 0:  # half boulders (sphere sunk by a third), half tilted blocks
                col, vis = _shape(client, "sphere", color, radius=r)
                pos, orn = _pose_enu(np.array([n, e, d + 0.3 * r]), np.zeros(3))
            else:
                size = [2 * r, 1.4 * r * rng.uniform(0.6, 1.0), r * rng.uniform(0.6, 1.0)]
                col, vis = _shape(client, "box", color, size=size)
                pos, orn = _pose_enu(np.array([n, e, d]), np.radians([rng.uniform(-20, 20), rng.uniform(-20, 20),
                                                                        rng.uniform(-180, 180)]))
            body = _static(client, col, vis, pos, orn)
            names[body] = f"rock_{i}"
            refl[body] = float(rc.reflectivity)
    for k, pipe in enumerate(world.pipelines):
        r = 0.5 * pipe.diameter
        pts = []
        for n, e in pipe.points_ne:
            pts.append(np.array([n, e, float(seabed.depth_at(n, e)) - r]))
        for j in range(len(pts) - 1):
            a, b = pts[j], pts[j + 1]
            if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
                continue
            axis = b - a
            length = float(np.linalg.norm(axis))
            x = axis / length
            y = cross(np.array([0.0, 0.0, 1.0]), x)
            y = y / np.linalg.norm(y) if np.linalg.norm(y) > 1e-9 else np.array([0.0, 1.0, 0.0])
            z = cross(x, y)
            q_ned = rotation_to_quat(np.column_stack([x, y, z]))
            pos = tuple(ned_to_enu(0.5 * (a + b)))
            orn = tuple(quat_to_xyzw(quat_enu_flu_from_ned_frd(q_ned)))
            col, vis = _shape(client, "cylinder", pipe.color, radius=r, length=length + pipe.diameter)
            body = _static(client, col, vis, pos, orn)
            names[body] = world.pipeline_name(k)
            refl[body] = float(pipe.reflectivity)
    return names
