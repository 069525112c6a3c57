"""Underwater image formation from a rendered colour image and its depth (pure NumPy).

Per colour channel (red, green, blue), for a pixel whose ray meets a surface at range r [m] and depth z
[m] below the surface, seen by a camera at depth z_c (a simplified Jaffe-McGlamery model):

    E   = S exp(-K_d z)  +  P exp(-c r) / (1 + (r / r0)^2)      sunlight from above + the vehicle's lamps
    I   = J E exp(-c r)  +  B_inf exp(-K_d z_c) (1 - exp(-c r))  direct signal + backscatter (veiling light)

J is the surface colour as rendered in white light, c the beam attenuation and K_d the diffuse
attenuation of the water (1/m, red highest in ocean and coastal water: red fades first), B_inf the
colour of the water column far away. Rays that meet nothing show the water column (r -> inf).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class WaterType:
    """Optical properties per channel (R, G, B) [1/m] and the far-field water colour."""

    attenuation: tuple[float, float, float]  #: beam attenuation c
    diffuse: tuple[float, float, float]  #: diffuse (downwelling) attenuation K_d
    veiling: tuple[float, float, float]  #: B_inf, water colour at infinite range (sunlit, at the surface)


#: Jerlov-like water types from clear ocean to turbid harbour water.
WATER_TYPES: dict[str, WaterType] = {
    "clear_ocean": WaterType((0.40, 0.065, 0.045), (0.35, 0.05, 0.03), (0.03, 0.20, 0.38)),
    "ocean": WaterType((0.45, 0.12, 0.10), (0.38, 0.08, 0.07), (0.04, 0.24, 0.34)),
    "coastal": WaterType((0.60, 0.30, 0.36), (0.45, 0.13, 0.17), (0.06, 0.30, 0.27)),
    "turbid": WaterType((1.30, 1.00, 1.15), (0.90, 0.60, 0.70), (0.18, 0.32, 0.24)),
}


def linear_depth(depth_buffer: np.ndarray, near: float, far: float) -> np.ndarray:
    """OpenGL depth buffer values (0..1) -> distance along the optical axis [m]."""
    return far * near / (far - (far - near) * depth_buffer)


def camera_rays(width: int, height: int, fov_y_deg: float) -> np.ndarray:
    """(h, w, 3) pixel rays in camera axes (x forward, y right, z down), scaled to x = 1."""
    t = np.tan(np.radians(fov_y_deg) / 2.0)
    aspect = width / height
    x = ((np.arange(width) + 0.5) / width * 2.0 - 1.0) * t * aspect
    y = ((np.arange(height) + 0.5) / height * 2.0 - 1.0) * t
    xx, yy = np.meshgrid(x, y)
    return np.stack([np.ones_like(xx), xx, yy], axis=-1)


def underwater(rgb: np.ndarray, axial_distance: np.ndarray, hit: np.ndarray, rays: np.ndarray,
               r_ned_cam: np.ndarray, camera_depth: float, water: WaterType, lamp_power: float,
               lamp_range: float, sun: float = 1.0, exposure: float | None = None) -> np.ndarray:
    """Underwater appearance (float32 image 0..1, (h, w, 3)) of a rendered image ``rgb`` (0..1).

    ``axial_distance`` is the linear depth along the optical axis [m], ``rays`` from
    :func:`camera_rays`. ``exposure``: a fixed gain, or None for auto exposure (mean brightness 0.4,
    gain within 1..40, the brightest 2% unclipped), as a camera would.
    """
    f32 = np.float32
    c = np.asarray(water.attenuation, dtype=f32)
    kd = np.asarray(water.diffuse, dtype=f32)
    b_inf = np.asarray(water.veiling, dtype=f32) * f32(sun) * np.exp(-kd * f32(max(camera_depth, 0.0)))
    ray_len = np.sqrt(np.einsum("hwk,hwk->hw", rays, rays, dtype=f32))
    r = np.where(hit, axial_distance.astype(f32) * ray_len, f32(0.0))
    down = (rays @ r_ned_cam[2, :].astype(f32)) / ray_len  # NED down component of each unit ray
    z = np.maximum(f32(camera_depth) + r * down, f32(0.0))
    trans = np.exp(-c * r[..., None])
    lamp = f32(lamp_power) / (f32(1.0) + (r / f32(lamp_range)) ** 2)
    irradiance = f32(sun) * np.exp(-kd * z[..., None]) + lamp[..., None] * trans
    out = rgb * irradiance * trans + b_inf * (f32(1.0) - trans)
    out = np.where(hit[..., None], out, b_inf)
    gain = exposure
    if gain is None:  # mean brightness 0.35 unless that would clip the brightest 2% of the image
        sub = out[::4, ::4]
        gain = min(0.35 / max(float(sub.mean()), 1e-6), 0.95 / max(float(np.percentile(sub, 98)), 1e-6))
        gain = float(np.clip(gain, 1.0, 40.0))
    return np.clip(out * f32(gain), 0.0, 1.0)
