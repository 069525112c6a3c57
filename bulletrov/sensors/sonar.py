"""Imaging sonar (``type: sonar``): a forward-looking multibeam, as ROVs carry, rendered from the Bullet
world with the physics of :mod:`bulletrov.sensors.acoustics`.

The sonar looks along its x axis (beams fan out in the sensor's x-y plane, port to starboard; the
vertical aperture spans its z axis); mounted inside its vehicle's hull it sees out through its housing
(the vehicle is not drawn for it). Each ping gives an intensity image of ``range_bins`` x ``beams``
(nearest range first, beams from port to starboard), put on the bus as ``sensors/NAME``
(``{"intensity", "range", "bearing"}``) for modules and observers. In a run folder
:mod:`bulletrov.recording.images` writes each ping as ``DIR/sensors/sonar/NAME_000123.npy`` (float32)
and a fan-shaped Cartesian picture ``NAME_000123.png`` (:meth:`SonarSensor.fan_image`: a time-varied
gain undoing the transmission loss, 40 log10 r + 2 alpha r, then dB: the strongest echo white,
``dynamic_range_db`` below it black; the file adds the fan's outline, range rings and that scale),
indexed in ``NAME.csv`` (t, frame, png, npy).
"""

from __future__ import annotations

import math
from typing import Any, ClassVar, Literal

import numpy as np
from bulletrov._pybullet import pb
from pydantic import Field, model_validator

from bulletrov.fields import KeyProblem, NonNegative, Number, Strict, VecN
from bulletrov.frames import ned_to_enu
from bulletrov.render.scene import hidden_from_tiny
from bulletrov.sensors.acoustics import beam_pattern, echo_image, fan_maps, time_varied_gain_db, to_display
from bulletrov.sensors.base import Sensor, Truth
from bulletrov.sensors.config import SensorConfig

#: units like these (fields of view [deg], range [m], bins, beams, -3 dB beam width [deg], absorption [dB/m])
PRESETS: dict[str, dict[str, Any]] = {
    # Oculus M750d, low-frequency mode (750 kHz): 130 x 20 deg, 512 beams, 1 deg beams
    "oculus_m750d": {"fov_deg": [130.0, 20.0], "range": [1.0, 40.0], "range_bins": 512, "beams": 512,
                     "beam_width_deg": 1.0, "absorption_db_per_m": 0.2},
    # BlueView P900-90 (900 kHz): 90 x 20 deg, 512 beams, 1 deg beams
    "blueview_p900": {"fov_deg": [90.0, 20.0], "range": [2.0, 60.0], "range_bins": 512, "beams": 512,
                      "beam_width_deg": 1.0, "absorption_db_per_m": 0.25},
}

#: vertical samples of the rendered view across the vertical aperture at its centre bearing
VERTICAL_SAMPLES = 64
#: horizontal samples per beam at the centre bearing (more towards the edges of a wide fan)
SAMPLES_PER_BEAM = 1.25
#: largest range a single rendered patch is spread over [m] (edges between surfaces are not spread)
MAX_SPREAD = 2.0


class SonarNoise(Strict):
    """Noise as HoloOcean's sonar has it: ``multiplicative`` (std of a factor N(1, s) per cell),
    ``additive`` (mean of an exponentially distributed noise floor per cell, intensity units),
    ``range`` (std [m] of each surface patch's range)."""

    multiplicative: Number = Field(0.0, ge=0)
    additive: Number = Field(0.0, ge=0)
    range: Number = Field(0.0, ge=0)


class SonarConfig(SensorConfig):
    rate: Number = 10.0
    preset: Literal["oculus_m750d", "blueview_p900"] = "oculus_m750d"
    fov_deg: VecN | None = Field(None, description="[horizontal, vertical] field of view [deg]")
    range: VecN | None = Field(None, description="[min, max] range [m]")
    range_bins: int | None = None
    beams: int | None = None
    beam_width_deg: Number | None = Field(None, description="horizontal -3 dB width of a beam [deg]")
    absorption_db_per_m: NonNegative | None = None
    speckle: bool = True
    noise: SonarNoise | None = None  # type: ignore[assignment]
    dynamic_range_db: Number = Field(50.0, gt=0)
    png: bool = True
    npy: bool = True
    renderer: Literal["auto", "gl", "tiny"] = "auto"

    @model_validator(mode="after")
    def _check(self) -> "SonarConfig":
        for key, value in PRESETS[self.preset].items():
            if getattr(self, key) is None:
                setattr(self, key, value)
        assert self.fov_deg is not None and self.range is not None
        if len(self.fov_deg) != 2 or not 1 <= self.fov_deg[0] <= 170 or not 1 <= self.fov_deg[1] <= 60:
            raise KeyProblem("fov_deg", "expected [horizontal, vertical] in [1, 170] and [1, 60] deg")
        if len(self.range) != 2 or not 0 < self.range[0] < self.range[1]:
            raise KeyProblem("range", "expected [min, max] with 0 < min < max [m]")
        if not 2 <= int(self.range_bins or 0) <= 4096:
            raise KeyProblem("range_bins", "must be in 2..4096")
        if not 2 <= int(self.beams or 0) <= 2048:
            raise KeyProblem("beams", "must be in 2..2048")
        if not 0 < float(self.beam_width_deg or 0) <= self.fov_deg[0]:
            raise KeyProblem("beam_width_deg", "must be positive and at most the horizontal field of view")
        return self


class SonarSensor(Sensor):
    """Forward-looking multibeam imaging sonar (see the module docstring)."""

    type_name = "sonar"
    Config = SonarConfig
    outputs = ()
    has_rows = False  # pings on the bus; in a run folder, images in DIR/sensors/sonar/ and their index NAME.csv
    files_folder: ClassVar[str] = "sensors/sonar"

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        eng = self.ctx.render  # the world it renders
        if eng is None:
            raise ValueError("sonar sensors need the bullet engine")
        cfg: SonarConfig = self.cfg  # type: ignore[assignment]
        assert cfg.fov_deg is not None and cfg.range is not None
        self.client = eng.client
        self.render = eng
        self.fov_h = math.radians(cfg.fov_deg[0])
        self.half_v = math.radians(cfg.fov_deg[1]) / 2.0
        self.r_min, self.r_max = float(cfg.range[0]), float(cfg.range[1])
        self.bins, self.n_beams = int(cfg.range_bins or 0), int(cfg.beams or 0)
        # a perspective view holding the fan: its vertical field wide enough for the aperture at the edges
        self.tan_h = math.tan(self.fov_h / 2.0)
        self.tan_v = math.tan(self.half_v) / math.cos(self.fov_h / 2.0)
        self.width = int(min(4096, math.ceil(SAMPLES_PER_BEAM * 2.0 * self.tan_h / (self.fov_h / self.n_beams))))
        self.height = int(math.ceil(VERTICAL_SAMPLES * self.tan_v / math.tan(self.half_v)))
        self.near = min(0.05, 0.5 * self.r_min)
        fov_v_deg = math.degrees(2.0 * math.atan(self.tan_v))
        self.projection = pb.computeProjectionMatrixFOV(fov_v_deg, self.tan_h / self.tan_v, self.near,
                                                        self.r_max, physicsClientId=self.client)
        self.ranges = (self.r_min + (np.arange(self.bins) + 0.5) * (self.r_max - self.r_min) / self.bins)
        self.bearings = ((np.arange(self.n_beams) + 0.5) / self.n_beams - 0.5) * self.fov_h
        self._pattern = beam_pattern(math.radians(float(cfg.beam_width_deg or 1.0)) / (self.fov_h / self.n_beams))
        self._fan = fan_maps(self.bins, self.n_beams, self.fov_h, self.r_min, self.r_max)
        #: [dB] per range bin: the picture's time-varied gain (the transmission loss undone)
        self.gain_db = time_varied_gain_db(self.ranges, float(cfg.absorption_db_per_m or 0.0))
        self._no_noise = np.zeros((self.height, self.width), dtype=np.float32)
        self._message: tuple[float, dict[str, np.ndarray], bool] | None = None
        self._gl: Any = None
        self.renderer = "tiny"
        from bulletrov.sensors.camera import open_gl

        #: the own vehicle, not drawn when the sonar sits inside its hull (it sees out through its housing)
        self.hidden_body: int | None = eng.body if self.inside_hull else None
        if cfg.renderer != "tiny":

            self._gl = open_gl(eng, self.width, self.height, self.name, required=cfg.renderer == "gl",
                               hide_body=self.hidden_body)
            if self._gl is not None:
                self.renderer = "gl"
        if self.renderer == "tiny":
            self._rays = _rays(self.width, self.height, self.tan_h, self.tan_v)

    # -- rendering ----------------------------------------------------------------------------------
    def geometry(self, truth: Truth) -> np.ndarray:
        """float32 (h, w, 4) per rendered pixel: range [m] (0: nothing), cos(incidence), reflectivity,
        body id + 1, top row first."""
        p = truth.point_ned(self.mount_position)
        r_s = truth.r_ned_frd @ self.r_body_sensor
        eye = ned_to_enu(p)
        view = pb.computeViewMatrix(eye.tolist(), ned_to_enu(p + r_s[:, 0]).tolist(), ned_to_enu(-r_s[:, 2]).tolist(),
                                    physicsClientId=self.client)
        if self._gl is not None:
            return self._gl.geometry(view, self.projection, eye)
        return self._tiny_geometry(view)

    def _tiny_geometry(self, view: Any) -> np.ndarray:
        """The geometry image from TinyRenderer: range from the depth buffer, normals from its gradient."""
        w, h = self.width, self.height
        proj = list(self.projection)
        proj[8] += 1.0 / w  # sample at the pixel centres (see the camera)
        proj[9] += 1.0 / h
        with hidden_from_tiny(self.client, self.hidden_body):
            _, _, _, depth, seg = pb.getCameraImage(w, h, view, proj, renderer=pb.ER_TINY_RENDERER, shadow=0,
                                                    physicsClientId=self.client)
        zbuf = np.asarray(depth, dtype=np.float64).reshape(h, w)
        mask = np.asarray(seg, dtype=np.int64).reshape(h, w)
        hit = (zbuf < 1.0 - 1e-6) & (mask >= 0)
        axial = self.r_max * self.near / (self.r_max - (self.r_max - self.near) * zbuf)
        pts = self._rays * axial[..., None]
        n = np.cross(np.gradient(pts, axis=1), np.gradient(pts, axis=0))
        n /= np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-12)
        unit = self._rays / np.linalg.norm(self._rays, axis=-1, keepdims=True)
        body = np.where(hit, mask & ((1 << 24) - 1), -1)
        refl = self.render.reflectivity
        lookup = np.vectorize(lambda b: refl.get(int(b), 0.5) if b >= 0 else 0.0, otypes=[float])
        out = np.zeros((h, w, 4), dtype=np.float32)
        out[..., 0] = np.where(hit, axial * np.linalg.norm(self._rays, axis=-1), 0.0)
        out[..., 1] = np.abs(np.sum(n * unit, axis=-1))
        out[..., 2] = lookup(body)
        out[..., 3] = body + 1
        return out

    def ping(self, truth: Truth) -> np.ndarray:
        """float32 (range_bins, beams) echo intensity at this instant (speckle and noise included)."""
        cfg: SonarConfig = self.cfg  # type: ignore[assignment]
        geo = self.geometry(truth)
        noise = cfg.noise
        rn = self._no_noise if noise is None or noise.range == 0 else \
            (noise.range * self.rng.standard_normal(self._no_noise.shape)).astype(np.float32)
        img = echo_image(geo, self.tan_h, self.tan_v, self.half_v, self.fov_h, self.r_min, self.r_max, self.bins,
                         self.n_beams, float(cfg.absorption_db_per_m or 0.0), rn, MAX_SPREAD)
        if len(self._pattern) > 1:
            from scipy.ndimage import convolve1d

            img = convolve1d(img, self._pattern, axis=1, mode="constant")
        if cfg.speckle:
            img *= self.rng.standard_exponential(img.shape)
        if noise is not None:
            if noise.multiplicative > 0:
                img *= np.maximum(1.0 + noise.multiplicative * self.rng.standard_normal(img.shape), 0.0)
            if noise.additive > 0:
                img += noise.additive * self.rng.standard_exponential(img.shape)
        return img.astype(np.float32)

    def fan_image(self, intensity: np.ndarray) -> np.ndarray:
        """uint8 fan-shaped Cartesian picture of an intensity image (dB after the time-varied gain
        :attr:`gain_db`; see the module docstring)."""
        import cv2

        disp = to_display(intensity, float(self.cfg.dynamic_range_db), self.gain_db)  # type: ignore[attr-defined]
        return cv2.remap(disp, self._fan[0], self._fan[1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                         borderValue=0)

    # -- measuring ----------------------------------------------------------------------------------
    def sample(self, truth: Truth) -> None:
        img = self.ping(truth)
        self.count += 1
        self._message = (truth.t, {"intensity": img, "range": self.ranges, "bearing": self.bearings}, True)
        self.last_delivered = self._message

    def take_message(self) -> tuple[float, dict[str, np.ndarray], bool] | None:
        msg, self._message = self._message, None
        return msg

    def close(self) -> None:
        if self._gl is not None:
            self._gl.release()
            self._gl = None


def _rays(width: int, height: int, tan_h: float, tan_v: float) -> np.ndarray:
    """(h, w, 3) pixel rays (x forward = 1, y right, z down) of a view with these half-field tangents."""
    x = ((np.arange(width) + 0.5) / width * 2.0 - 1.0) * tan_h
    y = ((np.arange(height) + 0.5) / height * 2.0 - 1.0) * tan_v
    xx, yy = np.meshgrid(x, y)
    return np.stack([np.ones_like(xx), xx, yy], axis=-1)
