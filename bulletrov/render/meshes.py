"""Triangle meshes of the shapes a Bullet world is made of (pure NumPy, no engine, no GL).

Every mesh is a :class:`Mesh`: float32 vertices (n, 3), unit normals (n, 3), texture coordinates
(n, 2) and uint32 triangle indices (m, 3), counter-clockwise seen from outside, in the shape's own
frame (PyBullet's conventions: a box centred on its origin, a cylinder along z).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: segments around a sphere or cylinder (and half as many rings on a sphere)
ROUND_SEGMENTS = 12


@dataclass(frozen=True)
class Mesh:
    vertices: np.ndarray  #: (n, 3) float32 [m]
    normals: np.ndarray  #: (n, 3) float32
    uvs: np.ndarray  #: (n, 2) float32
    indices: np.ndarray  #: (m, 3) uint32

    @staticmethod
    def of(vertices: np.ndarray, normals: np.ndarray, uvs: np.ndarray, indices: np.ndarray) -> "Mesh":
        return Mesh(np.ascontiguousarray(vertices, dtype=np.float32), np.ascontiguousarray(normals, dtype=np.float32),
                    np.ascontiguousarray(uvs, dtype=np.float32), np.ascontiguousarray(indices, dtype=np.uint32))

    def bounding_sphere(self) -> tuple[np.ndarray, float]:
        """(centre, radius) [m] of a sphere holding every vertex (the box's centre and half diagonal)."""
        lo, hi = self.vertices.min(axis=0), self.vertices.max(axis=0)
        centre = 0.5 * (lo + hi)
        return centre.astype(float), float(np.linalg.norm(self.vertices - centre, axis=1).max())


def box(size: np.ndarray | list[float]) -> Mesh:
    """A box with edge lengths ``size`` (x, y, z) [m], centred on the origin; flat-shaded faces."""
    h = 0.5 * np.asarray(size, dtype=float)
    verts, norms, uvs, idx = [], [], [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            n = np.zeros(3)
            n[axis] = sign
            u_ax, v_ax = [a for a in range(3) if a != axis]
            if sign < 0:
                u_ax, v_ax = v_ax, u_ax  # keep the winding counter-clockwise seen from outside
            base = len(verts)
            for du, dv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                p = n * h
                p[u_ax] = du * h[u_ax]
                p[v_ax] = dv * h[v_ax]
                verts.append(p)
                norms.append(n)
                uvs.append([0.5 * (du + 1), 0.5 * (dv + 1)])
            idx += [[base, base + 1, base + 2], [base, base + 2, base + 3]]
    return Mesh.of(np.array(verts), np.array(norms), np.array(uvs), np.array(idx))


def sphere(radius: float, segments: int = ROUND_SEGMENTS) -> Mesh:
    """A UV sphere of ``radius`` [m] centred on the origin."""
    rings = max(4, segments // 2)
    th = np.linspace(0.0, math.pi, rings + 1)  # from the north pole (+z)
    ph = np.linspace(0.0, 2.0 * math.pi, segments + 1)
    tt, pp = np.meshgrid(th, ph, indexing="ij")
    n = np.stack([np.sin(tt) * np.cos(pp), np.sin(tt) * np.sin(pp), np.cos(tt)], axis=-1).reshape(-1, 3)
    uv = np.stack([pp / (2 * math.pi), 1.0 - tt / math.pi], axis=-1).reshape(-1, 2)
    c = segments + 1
    i, j = np.meshgrid(np.arange(rings), np.arange(segments), indexing="ij")
    a = (i * c + j).ravel()
    tri = np.concatenate([np.stack([a, a + c, a + c + 1], 1), np.stack([a, a + c + 1, a + 1], 1)])
    return Mesh.of(radius * n, n, uv, tri)


def cylinder(radius: float, length: float, segments: int = ROUND_SEGMENTS) -> Mesh:
    """A closed cylinder of ``radius`` and ``length`` [m] along z, centred on the origin."""
    ph = np.linspace(0.0, 2.0 * math.pi, segments + 1)
    cs, sn = np.cos(ph), np.sin(ph)
    hz = 0.5 * length
    side_n = np.column_stack([cs, sn, np.zeros_like(cs)])
    bottom = np.column_stack([radius * cs, radius * sn, np.full_like(cs, -hz)])
    top = bottom + np.array([0.0, 0.0, length])
    verts = [bottom, top]
    norms = [side_n, side_n]
    uvs = [np.column_stack([ph / (2 * math.pi), np.zeros_like(ph)]), np.column_stack([ph / (2 * math.pi), np.ones_like(ph)])]
    c = segments + 1
    j = np.arange(segments)
    tris = [np.stack([j, j + 1, c + j + 1], 1), np.stack([j, c + j + 1, c + j], 1)]
    base = 2 * c
    for z, s in ((hz, 1.0), (-hz, -1.0)):  # caps: a centre vertex and a ring
        ring = np.column_stack([radius * cs, radius * sn, np.full_like(cs, z)])
        verts += [np.array([[0.0, 0.0, z]]), ring]
        norms += [np.array([[0.0, 0.0, s]]), np.tile([0.0, 0.0, s], (c, 1))]
        uvs += [np.array([[0.5, 0.5]]), np.column_stack([0.5 + 0.5 * cs, 0.5 + 0.5 * sn])]
        centre, r0 = base, base + 1
        fan = np.stack([np.full(segments, centre), r0 + j, r0 + j + 1], 1)
        tris.append(fan if s > 0 else fan[:, [0, 2, 1]])
        base += 1 + c
    return Mesh.of(np.vstack(verts), np.vstack(norms), np.vstack(uvs), np.vstack(tris))


def plane(size: float = 1000.0) -> Mesh:
    """A square of side ``size`` [m] in the xy plane, facing +z."""
    h = 0.5 * size
    v = np.array([[-h, -h, 0], [h, -h, 0], [h, h, 0], [-h, h, 0]], dtype=float)
    return Mesh.of(v, np.tile([0.0, 0.0, 1.0], (4, 1)), v[:, :2] / 4.0, np.array([[0, 1, 2], [0, 2, 3]]))


def load_obj(path: str | Path, scale: np.ndarray | list[float] = (1.0, 1.0, 1.0)) -> Mesh:
    """A Wavefront .obj file (v, vt, vn, f; polygons fanned into triangles), scaled per axis.

    Faces without normals get flat ones. Raises ValueError when the file cannot be read.
    """
    vs: list[list[float]] = []
    vts: list[list[float]] = []
    vns: list[list[float]] = []
    corners: list[tuple[int, int, int]] = []
    try:
        lines = Path(path).read_text(errors="replace").splitlines()
    except OSError as e:
        raise ValueError(f"cannot read mesh {path}: {e}") from None
    for line in lines:
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v":
            vs.append([float(x) for x in parts[1:4]])
        elif parts[0] == "vt":
            vts.append([float(x) for x in parts[1:3]] + [0.0] * (2 - len(parts[1:3])))
        elif parts[0] == "vn":
            vns.append([float(x) for x in parts[1:4]])
        elif parts[0] == "f":
            face = []
            for token in parts[1:]:
                f = (token.split("/") + ["", ""])[:3]
                ids = []
                for k, arr in zip(f, (vs, vts, vns)):
                    ids.append((int(k) - 1 if int(k) > 0 else len(arr) + int(k)) if k else -1)
                face.append((ids[0], ids[1], ids[2]))
            for k in range(1, len(face) - 1):
                corners += [face[0], face[k], face[k + 1]]
    if not corners:
        raise ValueError(f"mesh {path} has no faces")
    c = np.array(corners)
    v = np.array(vs, dtype=float)[c[:, 0]] * np.asarray(scale, dtype=float)
    uv = np.array(vts, dtype=float)[c[:, 1]] if vts and np.all(c[:, 1] >= 0) else np.zeros((len(c), 2))
    tri = v.reshape(-1, 3, 3)
    flat = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    flat /= np.maximum(np.linalg.norm(flat, axis=1, keepdims=True), 1e-12)
    if vns and np.all(c[:, 2] >= 0):
        n = np.array(vns, dtype=float)[c[:, 2]] / np.asarray(scale, dtype=float)
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    else:
        n = np.repeat(flat, 3, axis=0)
    return Mesh.of(v, n, uv, np.arange(len(c)).reshape(-1, 3))


def grid(x: np.ndarray, y: np.ndarray, z: np.ndarray, texture_size: float,
         _normals_from: tuple | None = None) -> Mesh:
    """A height grid: vertices (x[i, j], y[i, j], z[i, j]) (world ENU, z up), smooth normals,
    texture coordinates x / texture_size, y / texture_size. Rows run north -> south (y falling)."""
    r, c = z.shape
    if _normals_from is not None:  # a tile: normals from the whole grid, so that tiles join smoothly
        fx, fy, fz, sl = _normals_from
        gy = np.gradient(fz, fy[:, 0], axis=0)[sl]
        gx = np.gradient(fz, fx[0, :], axis=1)[sl]
    else:
        gy = np.gradient(z, y[:, 0], axis=0) if r > 1 else np.zeros_like(z)
        gx = np.gradient(z, x[0, :], axis=1) if c > 1 else np.zeros_like(z)
    n = np.column_stack([-gx.ravel(), -gy.ravel(), np.ones(z.size)])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    v = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    uv = v[:, :2] / texture_size
    i, j = np.meshgrid(np.arange(r - 1), np.arange(c - 1), indexing="ij")
    a = (i * c + j).ravel()
    # rows north -> south: counter-clockwise seen from above is a, a+c, a+c+1 / a, a+c+1, a+1
    tri = np.concatenate([np.stack([a, a + c, a + c + 1], 1), np.stack([a, a + c + 1, a + 1], 1)])
    return Mesh.of(v, n, uv, tri)


def tiles(mesh_rows: int, mesh_cols: int, x: np.ndarray, y: np.ndarray, z: np.ndarray, texture_size: float,
          tile: int = 16) -> list[Mesh]:
    """:func:`grid` cut into tiles of ``tile`` x ``tile`` cells (sharing their edge vertices), so that a
    renderer can skip the tiles outside its view."""
    out = []
    for i0 in range(0, mesh_rows - 1, tile):
        for j0 in range(0, mesh_cols - 1, tile):
            i1, j1 = min(i0 + tile, mesh_rows - 1), min(j0 + tile, mesh_cols - 1)
            sl = (slice(i0, i1 + 1), slice(j0, j1 + 1))
            out.append(grid(x[sl], y[sl], z[sl], texture_size, _normals_from=(x, y, z, sl)))
    return out
