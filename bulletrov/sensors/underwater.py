"""Underwater image formation from a rendered colour image and its depth (pure NumPy).

Per colour channel (red, green, blue), for a pixel whose ray meets a surface at range r [m] and depth z
[m] below the surface, seen by a camera at depth z_c (a simplified Jaffe-McGlamery model):

    E   = S exp(-K_d z)  +  P exp(-c r) / (1 + (r / r0)^2)      sunlight from above + the vehicle's lamps
    I   = J E exp(-c r)                                          direct signal
        + B_inf exp(-K_d z_c) (1 - exp(-c r))                    backscatter of sunlight (veiling light)
        + k b P (1 - exp(-2 c min(r, 2 r0))) / (2 c)             backscatter of the lamps' light

J is the surface colour as rendered in white light, c the beam attenuation and K_d the diffuse
attenuation of the water (1/m, red highest in ocean and coastal water: red fades first), B_inf the
colour of the water column far away, b the scattering coefficient and k = 0.05 the fraction scattered
back towards the camera. Rays that meet nothing show the water column (r -> inf).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bulletrov._jit import ahead, kernel


@dataclass(frozen=True)
class WaterType:
    """Optical properties per channel (R, G, B) [1/m] and the far-field water colour."""

    attenuation: tuple[float, float, float]  #: beam attenuation c
    diffuse: tuple[float, float, float]  #: diffuse (downwelling) attenuation K_d
    veiling: tuple[float, float, float]  #: B_inf, water colour at infinite range (sunlit, at the surface)
    scattering: tuple[float, float, float] = (0.05, 0.05, 0.05)  #: scattering coefficient b


#: Jerlov-like water types from clear ocean to turbid harbour water.
WATER_TYPES: dict[str, WaterType] = {
    "clear_ocean": WaterType((0.40, 0.065, 0.045), (0.35, 0.05, 0.03), (0.03, 0.20, 0.38), (0.03, 0.03, 0.03)),
    "ocean": WaterType((0.45, 0.12, 0.10), (0.38, 0.08, 0.07), (0.04, 0.24, 0.34), (0.06, 0.06, 0.06)),
    "coastal": WaterType((0.60, 0.30, 0.36), (0.45, 0.13, 0.17), (0.06, 0.30, 0.27), (0.25, 0.25, 0.25)),
    "turbid": WaterType((1.30, 1.00, 1.15), (0.90, 0.60, 0.70), (0.18, 0.32, 0.24), (0.90, 0.85, 0.85)),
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


@kernel
def _underwater_pixels(rgba: np.ndarray, axial: np.ndarray, hit: np.ndarray, rays: np.ndarray, down_row: np.ndarray,
                       camera_depth: float, c: np.ndarray, kd: np.ndarray, b_inf: np.ndarray, b: np.ndarray,
                       sun: float, lamp_power: float, lamp_range: float) -> np.ndarray:
    """The per-pixel model of the module docstring (one pass, float32 (h, w, 3), before exposure)."""
    h, w = axial.shape
    out = np.empty((h, w, 3), dtype=np.float32)
    r_max = 2.0 * lamp_range
    for i in range(h):
        for j in range(w):
            # float64 arithmetic both ways (NumPy 2 keeps a float32 times a Python float in float32;
            # numba keeps float() of a float32 a float32: np.float64 both ways)
            rx, ry, rz = np.float64(rays[i, j, 0]), np.float64(rays[i, j, 1]), np.float64(rays[i, j, 2])
            ray_len = math.sqrt(rx * rx + ry * ry + rz * rz)
            if hit[i, j]:
                r = np.float64(axial[i, j]) * ray_len
                z = max(camera_depth + r * (rx * down_row[0] + ry * down_row[1] + rz * down_row[2]) / ray_len, 0.0)
                q = r / lamp_range
                lamp = lamp_power / (1.0 + q * q)
                r_lamp = min(r, r_max)
                for k in range(3):
                    trans = math.exp(-c[k] * r)
                    irr = sun * math.exp(-kd[k] * z) + lamp * trans
                    back_lamp = 0.05 * lamp_power * b[k] * (1.0 - math.exp(-2.0 * c[k] * r_lamp)) / (2.0 * c[k])
                    out[i, j, k] = rgba[i, j, k] / 255.0 * irr * trans + b_inf[k] * (1.0 - trans) + back_lamp
            else:
                for k in range(3):
                    back_lamp = 0.05 * lamp_power * b[k] * (1.0 - math.exp(-2.0 * c[k] * r_max)) / (2.0 * c[k])
                    out[i, j, k] = b_inf[k] + back_lamp
    return out


def shading_terms(water: WaterType, camera_depth: float, lamp_power: float, lamp_range: float,
                  sun: float = 1.0) -> dict[str, np.ndarray | float]:
    """The model's coefficients for a camera at ``camera_depth`` [m]: c, kd, b (1/m), b_inf (the
    veiling light at the camera's depth), sun, lamp_power, lamp_range and ``background``, the colour of
    a ray that meets nothing (what a shader needs)."""
    c = np.asarray(water.attenuation, dtype=np.float64)
    kd = np.asarray(water.diffuse, dtype=np.float64)
    b = np.asarray(water.scattering, dtype=np.float64)
    b_inf = np.asarray(water.veiling, dtype=np.float64) * sun * np.exp(-kd * max(camera_depth, 0.0))
    r_max = 2.0 * lamp_range
    background = b_inf + 0.05 * lamp_power * b * (1.0 - np.exp(-2.0 * c * r_max)) / (2.0 * c)
    return {"c": c, "kd": kd, "b": b, "b_inf": b_inf, "sun": float(sun), "lamp_power": float(lamp_power),
            "lamp_range": float(lamp_range), "background": background}


def auto_gain(radiance: np.ndarray) -> float:
    """Auto exposure of a linear image (h, w, 3 or more channels; the first 3 are RGB): mean brightness
    0.35 unless that would clip the brightest 2%, gain within 1..100, from every 4th pixel."""
    sub = radiance[::4, ::4, :3]
    gain = min(0.35 / max(float(sub.mean()), 1e-6), 0.95 / max(float(np.percentile(sub, 98)), 1e-6))
    return float(np.clip(gain, 1.0, 100.0))


def underwater(rgba: np.ndarray, axial_distance: np.ndarray, hit: np.ndarray, rays: np.ndarray,
               r_ned_cam: np.ndarray, camera_depth: float, water: WaterType, lamp_power: float,
               lamp_range: float, sun: float = 1.0, exposure: float | None = None) -> np.ndarray:
    """Underwater appearance (uint8 (h, w, 3)) of a rendered image ``rgba`` (uint8 (h, w, 3 or 4)).

    ``axial_distance`` is the linear depth along the optical axis [m], ``rays`` from
    :func:`camera_rays`. ``exposure``: a fixed gain, or None for auto exposure (:func:`auto_gain`),
    as a camera would.
    """
    kd = np.asarray(water.diffuse, dtype=np.float64)
    b_inf = np.asarray(water.veiling, dtype=np.float64) * sun * np.exp(-kd * max(camera_depth, 0.0))
    out = _underwater_pixels(rgba, axial_distance, hit, rays, np.ascontiguousarray(r_ned_cam[2, :], dtype=np.float64),
                             float(camera_depth), np.asarray(water.attenuation, dtype=np.float64), kd, b_inf,
                             np.asarray(water.scattering, dtype=np.float64), float(sun), float(lamp_power),
                             float(lamp_range))
    gain = exposure if exposure is not None else auto_gain(out)
    return _to_uint8(out, np.float32(gain))


def expose_with_range(radiance: np.ndarray, exposure: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """uint8 (h, w, 3) of the first 3 channels of the linear float32 ``radiance`` (h, w, 4), with a fixed
    gain or auto exposure (None), and its 4th, the range [m] with 0 for no hit, as float32 (h, w) with
    inf there, in one pass over the image."""
    gain = exposure if exposure is not None else auto_gain(radiance)
    return _rgb_to_uint8_and_range(radiance, np.float32(gain))


def expose_with_range_ahead() -> None:
    """Have :func:`expose_with_range`'s kernel compiled before the run's loop (:func:`bulletrov._jit.ahead`)."""
    ahead(_rgb_to_uint8_and_range, np.zeros((1, 1, 4), dtype=np.float32), np.float32(1.0))


@kernel
def _rgb_to_uint8_and_range(img: np.ndarray, gain: np.float32) -> tuple[np.ndarray, np.ndarray]:
    h, w, _ = img.shape
    src = img.reshape(h * w * 4)  # one flat loop: a third faster than three nested ones
    out = np.empty(h * w * 3, dtype=np.uint8)
    rng = np.empty(h * w, dtype=np.float32)
    for p in range(h * w):
        for k in range(3):
            v = np.float64(src[4 * p + k] * gain)  # the float32 product, then float64 (as _to_uint8)
            out[3 * p + k] = np.uint8(255.0 * min(max(v, 0.0), 1.0) + 0.5)
        r = src[4 * p + 3]
        rng[p] = r if r > 0.0 else np.float32(np.inf)  # (NaN too, as np.where(r > 0, r, inf))
    return out.reshape(h, w, 3), rng.reshape(h, w)


@kernel
def _to_uint8(img: np.ndarray, gain: np.float32) -> np.ndarray:
    h, w, n = img.shape
    out = np.empty((h, w, n), dtype=np.uint8)
    for i in range(h):
        for j in range(w):
            for k in range(n):
                v = np.float64(img[i, j, k] * gain)  # the float32 product, then float64 (both ways)
                out[i, j, k] = np.uint8(255.0 * min(max(v, 0.0), 1.0) + 0.5)
    return out
