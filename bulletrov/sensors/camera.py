"""Camera: off-screen frames of the Bullet world with the underwater appearance of
:mod:`bulletrov.sensors.underwater`.

``renderer: auto`` (the default) draws with the rasteriser of :mod:`bulletrov.render.gl` (moderngl on a
headless EGL context, the model in its shaders) where a context can be created, else with PyBullet's
TinyRenderer (one line on stderr says so); ``gl`` or ``tiny`` force one.

The camera looks along its x axis (image right = y, image down = z) at the mount pose; mounted inside
its vehicle's hull it sees out as through its housing's window (the vehicle is not drawn for it). Each sample is a
frame (t, RGB uint8, range [m]; with ``segmentation: true`` the body id per pixel in
:attr:`CameraSensor.last_segmentation`) handed to the observers' ``on_frame``: in a run folder
:mod:`bulletrov.recording.images` writes them (``DIR/camera/NAME_000123.png``, the range and
segmentation images, ``NAME.mp4``, the index ``NAME.csv``). Without a run folder the frames are kept in
``self.frames``. ``type: depth_camera`` is the same camera for its range image (an RGB-D camera with
``png: true``), with ``depth_noise`` if configured.
"""

from __future__ import annotations

import math
import sys
from typing import TYPE_CHECKING, Any, Literal, Union

import numpy as np
from bulletrov._pybullet import pb
from pydantic import Field, model_validator

from bulletrov.fields import KeyProblem, Number, Strict
from bulletrov.frames import ned_to_enu
from bulletrov.render.scene import hidden_from_tiny
from bulletrov.sensors.base import Sensor, Truth
from bulletrov.sensors.config import SensorConfig
from bulletrov.sensors.underwater import WATER_TYPES, WaterType, camera_rays, expose_with_range, \
    expose_with_range_ahead, linear_depth, shading_terms, underwater

if TYPE_CHECKING:
    from bulletrov.engines.base import RenderWorld

Renderer = Literal["auto", "gl", "tiny"]


class LampConfig(Strict):
    """The vehicle's lamps (co-located with the camera): relative power and the range r0 of the falloff."""

    power: Number = 0.6
    range: Number = 4.0


class DepthNoise(Strict):
    """Noise of the range image: Gaussian, std = ``std`` + ``proportional`` * range [m]."""

    std: Number = Field(0.0, ge=0)
    proportional: Number = Field(0.0, ge=0)


class CameraConfig(SensorConfig):
    rate: Number = 5.0
    width: int = Field(320, ge=16, le=4096)
    height: int = Field(240, ge=16, le=4096)
    fov_deg: Number = Field(70.0, description="vertical field of view [deg]")
    near: Number = 0.05
    far: Number = 60.0
    water: Union[Literal["clear_ocean", "ocean", "coastal", "turbid"], dict[str, list[float]]] = "coastal"
    lamps: LampConfig = Field(default_factory=LampConfig)
    exposure: Union[Literal["auto"], float] = Field("auto", description="'auto' or a fixed gain")
    png: bool = True
    video: bool = False
    depth_image: bool = False
    segmentation: bool = Field(False, description="write the body id per pixel (16-bit PNG, id + 1)")
    depth_noise: DepthNoise | None = None
    renderer: Renderer = "auto"

    @model_validator(mode="after")
    def _check(self) -> "CameraConfig":
        if not 1 < self.fov_deg < 170:
            raise KeyProblem("fov_deg", "must be in (1, 170) deg")
        if not 0 < self.near < self.far:
            raise KeyProblem("far", "needs 0 < near < far")
        if isinstance(self.water, dict):
            keys = {"attenuation", "diffuse", "veiling"}
            if not keys <= set(self.water) <= keys | {"scattering"} or any(len(v) != 3 for v in self.water.values()):
                raise KeyProblem("water", "a custom water type needs attenuation, diffuse, veiling and optionally "
                                          "scattering (3 values each, R G B)")
        return self

    def water_type(self) -> WaterType:
        if isinstance(self.water, str):
            return WATER_TYPES[self.water]
        w = self.water
        return WaterType(tuple(w["attenuation"]), tuple(w["diffuse"]), tuple(w["veiling"]),  # type: ignore[arg-type]
                         tuple(w.get("scattering", [0.3 * a for a in w["attenuation"]])))  # type: ignore[arg-type]


class CameraSensor(Sensor):
    """Underwater camera frames (RGB uint8, shape (height, width, 3)) and range images [m]."""

    type_name = "camera"
    Config = CameraConfig
    outputs = ()
    has_rows = False  # frames to the observers (on_frame); in a run folder DIR/camera/ and its index NAME.csv

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        eng = self.ctx.render  # the world it renders
        if eng is None:
            raise ValueError("camera sensors need the bullet engine")
        cfg: CameraConfig = self.cfg  # type: ignore[assignment]
        self.client = eng.client
        self.water = cfg.water_type()
        self.projection = pb.computeProjectionMatrixFOV(cfg.fov_deg, cfg.width / cfg.height, cfg.near, cfg.far,
                                                        physicsClientId=self.client)
        # TinyRenderer samples each pixel at its corner: half a pixel more in x and y puts its samples
        # at the pixel centres (where camera_rays and the GL renderer have them)
        tiny = list(self.projection)
        tiny[8] += 1.0 / cfg.width
        tiny[9] += 1.0 / cfg.height
        self._tiny_projection = tiny
        self._rays = camera_rays(cfg.width, cfg.height, cfg.fov_deg).astype(np.float32)
        self._ray_len = np.linalg.norm(self._rays, axis=-1)
        #: (t, rgb, range) of every frame while :attr:`keep_frames` (no run folder takes them)
        self.frames: list[tuple[float, np.ndarray, np.ndarray]] = []
        self.capture_steps: list[int] | None = None  #: set by ``bulletrov capture``: sample only here
        self._new_frame: tuple[float, np.ndarray, np.ndarray] | None = None
        #: body id per pixel of the last frame (-1: water), with ``segmentation: true``
        self.last_segmentation: np.ndarray | None = None
        self._gl: Any = None
        self.renderer = "tiny"  #: what draws the frames: "gl" or "tiny"
        #: the own vehicle, not drawn when the camera sits inside its hull (it sees out as through its housing)
        self.hidden_body: int | None = eng.body if self.inside_hull else None
        if cfg.renderer != "tiny":
            self._gl = open_gl(eng, cfg.width, cfg.height, self.name, required=cfg.renderer == "gl",
                               hide_body=self.hidden_body)
            if self._gl is not None:
                self.renderer = "gl"
                expose_with_range_ahead()  # its kernel compiled before the loop

    # -- scheduling (capture mode samples at given steps only) --------------------------------------
    def due(self, k: int) -> bool:
        if self.capture_steps is not None:
            return k in self.capture_steps
        return super().due(k)

    def steps_to_next(self, k: int) -> int:
        if self.capture_steps is not None:
            later = [s - k for s in self.capture_steps if s > k]
            return min(later) if later else 1 << 60
        return super().steps_to_next(k)

    # -- rendering ----------------------------------------------------------------------------------
    def camera_pose(self, truth: Truth) -> tuple[np.ndarray, np.ndarray]:
        """(position NED [m], rotation camera axes -> NED) at this instant."""
        r_cam = truth.r_ned_frd @ self.r_body_sensor
        return truth.point_ned(self.mount_position), r_cam

    def render(self, truth: Truth) -> tuple[np.ndarray, np.ndarray]:
        """(RGB uint8 (h, w, 3) with the underwater appearance, range [m] per pixel, inf where no hit)."""
        cfg: CameraConfig = self.cfg  # type: ignore[assignment]
        p, r_cam = self.camera_pose(truth)
        eye = ned_to_enu(p)
        target = ned_to_enu(p + r_cam[:, 0])
        up = ned_to_enu(-r_cam[:, 2])
        view = pb.computeViewMatrix(eye.tolist(), target.tolist(), up.tolist(), physicsClientId=self.client)
        gain = None if cfg.exposure == "auto" else float(cfg.exposure)
        if self._gl is not None:
            terms = shading_terms(self.water, float(p[2]), cfg.lamps.power, cfg.lamps.range)
            rgba, ids = self._gl.camera(view, self.projection, eye, terms, want_ids=cfg.segmentation)
            self.last_segmentation = None if ids is None else ids.copy()
            return expose_with_range(rgba, gain)
        with hidden_from_tiny(self.client, self.hidden_body):
            _, _, rgba, depth_buf, seg = pb.getCameraImage(
                cfg.width, cfg.height, view, self._tiny_projection, renderer=pb.ER_TINY_RENDERER, shadow=0,
                lightDirection=[0.2, 0.1, 1.0], lightAmbientCoeff=0.55, lightDiffuseCoeff=0.55,
                lightSpecularCoeff=0.0, flags=0 if cfg.segmentation else pb.ER_NO_SEGMENTATION_MASK,
                physicsClientId=self.client)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(cfg.height, cfg.width, 4)
        zbuf = np.asarray(depth_buf, dtype=np.float32).reshape(cfg.height, cfg.width)
        hit = zbuf < 1.0 - 1e-6
        axial = linear_depth(zbuf, np.float32(cfg.near), np.float32(cfg.far))
        img = underwater(rgb, axial, hit, self._rays, r_cam, float(p[2]), self.water, cfg.lamps.power,
                         cfg.lamps.range, exposure=gain)
        if cfg.segmentation:
            mask = np.asarray(seg, dtype=np.int64).reshape(cfg.height, cfg.width)
            self.last_segmentation = np.where(mask >= 0, mask & ((1 << 24) - 1), -1).astype(np.int32)
        return img, np.where(hit, axial * self._ray_len, math.inf)

    def measured_range(self, rng: np.ndarray) -> np.ndarray:
        """The range image with ``depth_noise`` (the sensor's random stream), inf kept where no hit."""
        noise = getattr(self.cfg, "depth_noise", None)
        if noise is None or (noise.std == 0 and noise.proportional == 0):
            return rng
        finite = np.isfinite(rng)
        sigma = noise.std + noise.proportional * np.where(finite, rng, 0.0)
        return np.where(finite, np.maximum(rng + sigma * self.rng.standard_normal(rng.shape), 0.0), rng)

    def take_frame(self) -> tuple[float, np.ndarray, np.ndarray] | None:
        frame, self._new_frame = self._new_frame, None
        return frame

    def axial_depth(self, rng: np.ndarray) -> np.ndarray:
        """A range image (along each pixel's ray) as depth along the optical axis [m], inf kept: the
        depth image of ROS (REP-118)."""
        return rng / self._ray_len

    def sample(self, truth: Truth) -> None:
        rgb, rng = self.render(truth)
        rng = self.measured_range(rng)
        self._new_frame = (truth.t, rgb, rng)
        self.count += 1
        if self.keep_frames:
            self.frames.append(self._new_frame)

    def body_names(self) -> dict[int, str]:
        """{body id: name} of what the segmentation image can show (the world's bodies, the vehicle)."""
        return body_names(self.ctx.render)

    def close(self) -> None:
        if self._gl is not None:
            self._gl.release()
            self._gl = None


class DepthCameraConfig(CameraConfig):
    rate: Number = 10.0
    png: bool = False
    depth_image: bool = True


class DepthCameraSensor(CameraSensor):
    """A camera for its range image (``NAME_depth_000123.png``, range in mm): RGB-D with ``png: true``."""

    type_name = "depth_camera"
    Config = DepthCameraConfig


def body_names(render: "RenderWorld | None") -> dict[int, str]:
    """{body id: name} of the bodies in a Bullet world: the world's, and the vehicle."""
    if render is None:
        return {}
    names = dict(render.world_bodies)
    names[int(render.body)] = "vehicle"
    return names


def open_gl(render: "RenderWorld", width: int, height: int, name: str, required: bool,
            hide_body: int | None = None) -> Any:
    """A :class:`~bulletrov.render.gl.GLRenderer` of the vehicle's world (every body but ``hide_body``),
    or None after one line on stderr when no GL context can be had (ValueError if ``required``)."""
    from bulletrov.render.gl import GLRenderer, GLUnavailable, create_context
    from bulletrov.render.scene import scene_of_world

    try:
        ctx = create_context()
    except GLUnavailable as e:
        if required:
            raise ValueError(f"renderer: gl, but no OpenGL context: {e}") from None
        print(f"bulletrov: {name}: no OpenGL context ({e}); rendering with TinyRenderer", file=sys.stderr)
        return None
    return GLRenderer(scene_of_world(render), width, height, ctx, hide_body=hide_body)
