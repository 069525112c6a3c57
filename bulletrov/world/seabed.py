"""The seabed as a function depth(north, east): flat, or a bilinearly interpolated heightmap.

Pure NumPy, no engine: the same terrain that the Bullet world is built from, queryable from code
(``Seabed.depth_at``) and ray-cast for sensors on engines without collision geometry.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import BinaryIO

import numpy as np

from bulletrov.errors import ConfigError
from bulletrov.input_files import (MAX_HEIGHTMAP_BYTES, MAX_HEIGHTMAP_PIXELS, check_pixels, open_image, open_input,
                                   quiet_pillow)
from bulletrov.world.config import SeabedConfig


def _read_npy(f: BinaryIO, path: Path) -> np.ndarray:
    """A .npy grid of numbers, its shape and type checked from the header before the data is read."""
    fmt = np.lib.format
    version = fmt.read_magic(f)
    if version == (1, 0):
        shape, _, dtype = fmt.read_array_header_1_0(f)
    elif version == (2, 0):
        shape, _, dtype = fmt.read_array_header_2_0(f)
    else:
        raise ConfigError(f".npy format version {version[0]}.{version[1]} (expected 1.0 or 2.0)", path)
    if len(shape) != 2 or min(shape) < 2:
        raise ConfigError("not a 2-D grid of at least 2x2", path)
    if dtype.kind not in "biuf":
        raise ConfigError(f"holds {dtype} values, not numbers", path)
    check_pixels(shape[1], shape[0], MAX_HEIGHTMAP_PIXELS, path)
    f.seek(0)
    return np.load(f, allow_pickle=False)


def load_heightmap(cfg: SeabedConfig) -> np.ndarray:
    """Depths [m, positive down] of a heightmap file, shape (rows north->south, columns west->east).

    The file is checked by kind, size and pixel count before it is decoded (see
    :mod:`bulletrov.input_files`: a regular file of at most MAX_HEIGHTMAP_BYTES, at most
    MAX_HEIGHTMAP_PIXELS from the PNG's or .npy's header). Raises ValueError with a one-line reason when the file is
    missing, refused, unreadable or not 2-D.
    """
    path = Path(str(cfg.heightmap))
    try:
        with open_input(path, MAX_HEIGHTMAP_BYTES, "heightmap") as f:
            if path.suffix.lower() == ".npy":
                raw = _read_npy(f, path).astype(float)
                normalised = None
            else:
                with open_image(f, path, MAX_HEIGHTMAP_PIXELS, "heightmap") as im, quiet_pillow():
                    arr = np.asarray(im)
                if arr.ndim == 3:
                    arr = arr[..., :3].mean(axis=2)
                full = 65535.0 if arr.dtype == np.uint16 or arr.max() > 255 else 255.0
                normalised = arr.astype(float) / full  # 0 black (deep) .. 1 white (shallow)
                raw = None
    except ConfigError as e:
        raise ValueError(f"heightmap {path.name}: {e.message}" if e.message != "file not found"
                         else f"heightmap not found: {path}") from None
    except Exception as e:  # any decoder error: the file is not a readable heightmap
        raise ValueError(f"cannot read heightmap {path.name}: {type(e).__name__}: {e}") from None
    grid = raw if raw is not None else normalised
    if grid is None or grid.ndim != 2 or min(grid.shape) < 2:
        raise ValueError(f"heightmap {path.name} is not a 2-D grid of at least 2x2")
    if not np.all(np.isfinite(grid)):
        raise ValueError(f"heightmap {path.name} has non-finite values")
    if normalised is not None:
        lo, hi = cfg.depth_range if cfg.depth_range is not None else (10.0, 30.0)
        return hi - normalised * (hi - lo)
    if cfg.depth_range is not None:
        lo, hi = cfg.depth_range
        span = float(grid.max() - grid.min())
        return lo + (grid - grid.min()) / span * (hi - lo) if span > 0 else np.full_like(grid, lo)
    return grid


class Seabed:
    """Depth of the bottom [m] at (north, east); ``inf`` where there is none (open water, off the map)."""

    def __init__(self, kind: str, depth: float = math.inf, depths: np.ndarray | None = None,
                 resolution: float = 1.0, center_ne: tuple[float, float] = (0.0, 0.0),
                 extent: float = math.inf) -> None:
        self.kind = kind  #: "none", "flat" or "heightmap"
        self.flat_depth = depth
        self.depths = depths
        self.resolution = float(resolution)
        self.center_ne = (float(center_ne[0]), float(center_ne[1]))
        self.extent = float(extent)
        if depths is not None:
            rows, cols = depths.shape
            self.north_max = self.center_ne[0] + 0.5 * (rows - 1) * self.resolution
            self.east_min = self.center_ne[1] - 0.5 * (cols - 1) * self.resolution

    @classmethod
    def from_config(cls, cfg: SeabedConfig | None) -> "Seabed":
        if cfg is None:
            return cls("none")
        if cfg.type == "flat":
            return cls("flat", depth=float(cfg.depth or 0.0), center_ne=tuple(cfg.center_ne), extent=cfg.extent)
        return cls("heightmap", depths=load_heightmap(cfg), resolution=cfg.resolution,
                   center_ne=tuple(cfg.center_ne))

    @property
    def bounds_ne(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """((north_min, east_min), (north_max, east_max)) of the bottom."""
        if self.depths is not None:
            rows, cols = self.depths.shape
            n_min = self.north_max - (rows - 1) * self.resolution
            e_max = self.east_min + (cols - 1) * self.resolution
            return (n_min, self.east_min), (self.north_max, e_max)
        h = 0.5 * self.extent
        return (self.center_ne[0] - h, self.center_ne[1] - h), (self.center_ne[0] + h, self.center_ne[1] + h)

    def depth_at(self, north: float | np.ndarray, east: float | np.ndarray) -> np.ndarray:
        """Bottom depth [m] (positive down) at the given NED north/east [m]; inf outside the bottom."""
        n = np.asarray(north, dtype=float)
        e = np.asarray(east, dtype=float)
        if self.kind == "none":
            return np.full(np.broadcast(n, e).shape, math.inf)
        (n0, e0), (n1, e1) = self.bounds_ne
        inside = (n >= n0) & (n <= n1) & (e >= e0) & (e <= e1)
        if self.kind == "flat":
            return np.where(inside, self.flat_depth, math.inf)
        assert self.depths is not None
        rows, cols = self.depths.shape
        fi = np.clip((self.north_max - n) / self.resolution, 0.0, rows - 1.0)
        fj = np.clip((e - self.east_min) / self.resolution, 0.0, cols - 1.0)
        i0 = np.minimum(np.floor(fi).astype(int), rows - 2)
        j0 = np.minimum(np.floor(fj).astype(int), cols - 2)
        a, b = fi - i0, fj - j0
        d = self.depths
        val = ((1 - a) * (1 - b) * d[i0, j0] + (1 - a) * b * d[i0, j0 + 1] + a * (1 - b) * d[i0 + 1, j0]
               + a * b * d[i0 + 1, j0 + 1])
        return np.where(inside, val, math.inf)

    def raycast(self, origin_ned: np.ndarray, direction_ned: np.ndarray, max_range: float) -> float:
        """Distance [m] along a ray to the bottom, or nan when it does not meet it within ``max_range``."""
        o = np.asarray(origin_ned, dtype=float)
        u = np.asarray(direction_ned, dtype=float)
        u = u / np.linalg.norm(u)
        if self.kind == "none":
            return math.nan
        if self.kind == "flat" and u[2] > 1e-12:
            s = (self.flat_depth - o[2]) / u[2]
            if 0.0 <= s <= max_range:
                p = o + s * u
                if math.isfinite(float(self.depth_at(p[0], p[1]))):
                    return float(s)
            return math.nan
        step = 0.25 * self.resolution if self.kind == "heightmap" else 0.25
        s = np.arange(0.0, max_range + step, step)
        pts = o[None, :] + s[:, None] * u[None, :]
        below = pts[:, 2] >= self.depth_at(pts[:, 0], pts[:, 1])
        if not below.any():
            return math.nan
        k = int(np.argmax(below))
        if k == 0:
            return 0.0
        lo, hi = s[k - 1], s[k]
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            p = o + mid * u
            if p[2] >= float(self.depth_at(p[0], p[1])):
                hi = mid
            else:
                lo = mid
        return float(hi) if hi <= max_range else math.nan
