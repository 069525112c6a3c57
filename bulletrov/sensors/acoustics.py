"""Imaging sonar physics (pure NumPy and compiled kernels, no engine): the echo of every surface patch
a forward-looking multibeam sonar sees, summed into a range x bearing image.

A patch seen in solid angle dOmega at range r [m], incidence angle theta (between the ray and the
surface normal) with Lambertian reflectivity mu (backscatter sigma = mu cos^2 theta per unit area, the
patch's area r^2 dOmega / cos theta) returns, after two-way spherical spreading (r^-4) and absorption
alpha [dB/m] over the path there and back:

    I = mu cos(theta) dOmega r^-2 10^(-2 alpha r / 10)          (transmission loss 40 log10 r + 2 alpha r dB)

in units where a reflector of mu = 1 at 1 m, face on, filling one steradian returns 1. The vertical
aperture is integrated (every patch within the vertical field of view adds to its beam), each patch's
echo spread over the range its footprint covers; the beam pattern of a uniform line array spreads
each beam's echoes over its neighbours; speckle multiplies each cell by an exponentially distributed
factor (the intensity of many random point scatterers, fully developed speckle). Occluded surfaces
return nothing: the acoustic shadow.
"""

from __future__ import annotations

import math

import numpy as np

from bulletrov._jit import kernel


def transmission_loss_db(r: np.ndarray | float, absorption_db_per_m: float) -> np.ndarray:
    """Two-way transmission loss [dB] at range r [m]: spherical spreading there and back, 40 log10 r,
    plus absorption 2 alpha r."""
    r = np.asarray(r, dtype=float)
    return 40.0 * np.log10(r) + 2.0 * absorption_db_per_m * r


def beam_pattern(beams_per_width: float, reach: float = 3.0) -> np.ndarray:
    """Kernel across beams of a uniform line array whose -3 dB width spans ``beams_per_width`` beam
    spacings: sinc^2(0.886 offset / width) (power), out to ``reach`` widths either side, summing to 1."""
    half = max(1, int(math.ceil(reach * beams_per_width)))
    k = np.arange(-half, half + 1, dtype=float)
    w = np.sinc(0.886 * k / max(beams_per_width, 1e-9)) ** 2
    return w / w.sum()


@kernel
def echo_image(geometry: np.ndarray, tan_h: float, tan_v: float, half_v: float, fov_h: float, r_min: float,
               r_max: float, bins: int, beams: int, absorption: float, range_noise: np.ndarray,
               max_spread: float) -> np.ndarray:
    """(bins, beams) echo intensity of a geometry image (h, w, 4: range [m] (0: nothing), cos(incidence),
    reflectivity, body id + 1; row 0 at the top, a perspective view whose half fields of view have
    tangents ``tan_h``, ``tan_v``). What lies outside the vertical aperture ``half_v`` [rad] either side
    or outside [r_min, r_max) is left out; ``range_noise`` (h, w) [m] is added to each patch's range."""
    h, w = geometry.shape[0], geometry.shape[1]
    out = np.zeros((bins, beams), dtype=np.float64)
    dx = 2.0 * tan_h / w
    dy = 2.0 * tan_v / h
    bin_len = (r_max - r_min) / bins
    tan_half_v = math.tan(half_v)
    alpha = absorption * 0.2 * math.log(10.0)  # 10^(-0.2 a r) = exp(-alpha r)
    for i in range(h):
        y = ((i + 0.5) / h * 2.0 - 1.0) * tan_v
        for j in range(w):
            # float32 images, float64 arithmetic both ways: NumPy 2 keeps float32 * a Python float in
            # float32, numba promotes it (and keeps float() of a float32 in float32): np.float64 both ways
            r = np.float64(geometry[i, j, 0])
            if r <= 0.0:
                continue
            x = ((j + 0.5) / w * 2.0 - 1.0) * tan_h
            q = math.sqrt(1.0 + x * x)
            # the part of the pixel's rows inside the vertical aperture (tan(elevation) = y / q)
            t0 = (y - 0.5 * dy) / q
            t1 = (y + 0.5 * dy) / q
            f0 = min(max((-tan_half_v - t0) / (t1 - t0), 0.0), 1.0)
            f1 = min(max((tan_half_v - t0) / (t1 - t0), 0.0), 1.0)
            if f1 <= f0:
                continue
            bearing = math.atan(x)
            b = int((bearing / fov_h + 0.5) * beams)
            if b < 0 or b >= beams:
                continue
            # the ranges the patch's footprint covers: from half-way to the neighbour above to half-way
            # to the one below (on the same surface; mirrored where there is one only)
            body = np.float64(geometry[i, j, 3])
            up = i > 0 and geometry[i - 1, j, 3] == body and geometry[i - 1, j, 0] > 0.0
            down = i < h - 1 and geometry[i + 1, j, 3] == body and geometry[i + 1, j, 0] > 0.0
            ra = 0.5 * (r + np.float64(geometry[i - 1, j, 0])) if up else r
            rb = 0.5 * (r + np.float64(geometry[i + 1, j, 0])) if down else r
            if up and not down:
                rb = 2.0 * r - ra
            elif down and not up:
                ra = 2.0 * r - rb
            if abs(rb - ra) > max_spread:
                ra, rb = r, r
            d_omega = dx * dy / (1.0 + x * x + y * y) ** 1.5
            noise = np.float64(range_noise[i, j])
            rn = r + noise
            e = (f1 - f0) * np.float64(geometry[i, j, 2]) * np.float64(geometry[i, j, 1]) * d_omega / (rn * rn) * math.exp(-alpha * rn)
            lo = min(ra + (rb - ra) * f0, ra + (rb - ra) * f1) + noise
            hi = max(ra + (rb - ra) * f0, ra + (rb - ra) * f1) + noise
            if hi - lo <= 1e-9 * bin_len:
                k = int(math.floor((rn - r_min) / bin_len))
                if 0 <= k < bins and rn >= r_min:
                    out[k, b] += e
                continue
            u0 = (lo - r_min) / bin_len
            u1 = (hi - r_min) / bin_len
            k0 = max(int(math.floor(u0)), 0)
            k1 = min(int(math.floor(u1)), bins - 1)
            for k in range(k0, k1 + 1):
                part = min(u1, k + 1.0) - max(u0, float(k))
                if part > 0.0:
                    out[k, b] += e * part / (u1 - u0)
    return out


def fan_maps(bins: int, beams: int, fov_h: float, r_min: float, r_max: float,
             height: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Look-up maps (float32 (H, W) column = beam, row = bin) of the fan-shaped Cartesian image: the
    sonar at the bottom centre, forward up, starboard right, ``height`` pixels to r_max (default: one
    per range bin); -1 outside the fan."""
    hgt = int(height or bins)
    scale = r_max / hgt
    half = min(fov_h / 2.0, math.pi / 2.0)
    wid = 2 * int(math.ceil(hgt * math.sin(half))) if fov_h < math.pi else 2 * hgt
    u = (np.arange(wid) + 0.5 - wid / 2.0) * scale
    v = (hgt - np.arange(hgt) - 0.5) * scale
    xx, yy = np.meshgrid(u, v)
    r = np.hypot(xx, yy)
    th = np.arctan2(xx, yy)
    row = (r - r_min) / (r_max - r_min) * bins - 0.5
    col = (th / fov_h + 0.5) * beams - 0.5
    outside = (r < r_min) | (r > r_max) | (np.abs(th) > fov_h / 2.0)
    row[outside] = -1.0
    col[outside] = -1.0
    return col.astype(np.float32), row.astype(np.float32)


def to_display(intensity: np.ndarray, dynamic_range_db: float, gain_db: np.ndarray | None = None) -> np.ndarray:
    """uint8 image of an intensity image (bins, beams) in dB: the strongest cell 255, ``dynamic_range_db``
    below it 0. ``gain_db`` (bins,) is added to each range bin first (a time-varied gain)."""
    if gain_db is not None:
        intensity = intensity * np.power(10.0, np.asarray(gain_db, dtype=float) / 10.0)[:, None]
    peak = float(intensity.max())
    if peak <= 0.0:
        return np.zeros(intensity.shape, dtype=np.uint8)
    db = 10.0 * np.log10(np.maximum(intensity, peak * 1e-12) / peak)
    return np.clip((db / dynamic_range_db + 1.0) * 255.0 + 0.5, 0.0, 255.0).astype(np.uint8)


def time_varied_gain_db(ranges: np.ndarray, absorption_db_per_m: float) -> np.ndarray:
    """The time-varied gain [dB] of the fan picture at each range bin centre [m]: the two-way
    transmission loss (:func:`transmission_loss_db`, 40 log10 r + 2 alpha r) undone, relative to the
    nearest bin, so that a reflector looks as bright at 40 m as at 4 m (a seabed still darkens with
    range as its grazing angle flattens, as on a real sonar's screen)."""
    loss = transmission_loss_db(np.asarray(ranges, dtype=float), absorption_db_per_m)
    return loss - loss[0]
