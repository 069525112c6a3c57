"""Sensor framework: declared outputs, mounts, one random stream each, noise/fault modifiers, CSV rows
``t, measured fields..., valid..., true fields...`` (how to add a sensor: docs/architecture.md).
"""

from __future__ import annotations

import functools
import math
import zlib
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, ClassVar

import numpy as np

from bulletrov.frames import cross, quat_from_euler, quat_to_rotation
from bulletrov.sample import SampleLayout
from bulletrov.modifiers.faults import Dropout, IncreasedVariance, WildPoints
from bulletrov.modifiers.noise import ConstantBias, GaussianNoise, Quantization, RandomWalkBias
from bulletrov.sensors.config import MountConfig, NoiseSpec, SensorConfig

if TYPE_CHECKING:
    from bulletrov.engines.base import RenderWorld

def _end(t: float | None) -> float:
    return math.inf if t is None else float(t)


FRAMES = ("ned", "frd", "sensor", "enu", "flu", "none")


@dataclass(frozen=True)
class Output:
    """One declared sensor output: name, shape, unit and frame."""

    name: str
    shape: tuple[int, ...]
    unit: str
    frame: str

    def __post_init__(self) -> None:
        if not self.name.isidentifier():
            raise TypeError(f"sensor output name {self.name!r} is not an identifier")
        if self.frame not in FRAMES:
            raise TypeError(f"sensor output {self.name!r}: frame must be one of {FRAMES}")
        if not all(isinstance(n, int) and n > 0 for n in self.shape):
            raise TypeError(f"sensor output {self.name!r}: shape must be positive integers")

    @property
    def size(self) -> int:
        return int(np.prod(self.shape)) if self.shape else 1

    def columns(self, prefix: str = "") -> list[str]:
        if self.size == 1:
            return [prefix + self.name]
        return [f"{prefix}{self.name}_{i + 1}" for i in range(self.size)]


@functools.lru_cache(maxsize=8)
def _layout(n_thrusters: int) -> SampleLayout:
    return SampleLayout(n_thrusters)


class Truth:
    """The true vehicle state at one instant, as the sensors see it (NED/FRD, SI)."""

    def __init__(self, t: float, sample: np.ndarray, n_thrusters: int,
                 current_ned: np.ndarray | None = None) -> None:
        layout = _layout(n_thrusters)
        self.t = t
        self.current_ned = np.zeros(3) if current_ned is None else np.asarray(current_ned, dtype=float)
        self.x = sample[layout.x]
        self.p_ned = sample[layout.p_ned]
        self.q_ned_frd = sample[layout.q_ned_frd]
        self.r_ned_frd = quat_to_rotation(np.ascontiguousarray(self.q_ned_frd))
        self.v_frd = sample[layout.v_frd]
        self.w_frd = sample[layout.w_frd]
        self.a_ned = sample[layout.accel_ned]
        self.alpha_frd = sample[layout.alpha_frd]

    def point_ned(self, r_frd: np.ndarray) -> np.ndarray:
        """World NED position of a point fixed in the body at r_frd [m] from the CO."""
        return self.p_ned + self.r_ned_frd @ r_frd

    def point_velocity_frd(self, r_frd: np.ndarray) -> np.ndarray:
        """Velocity over ground of a body-fixed point, body FRD [m/s]."""
        return self.v_frd + cross(self.w_frd, r_frd)

    def point_water_velocity_frd(self, r_frd: np.ndarray) -> np.ndarray:
        """Velocity through the water of a body-fixed point, body FRD [m/s] (the current taken out)."""
        return self.point_velocity_frd(r_frd) - self.r_ned_frd.T @ self.current_ned


@dataclass
class SensorContext:
    """What sensors may query besides the vehicle state."""

    gravity: float
    water_density: float
    seed: int
    #: ray cast: (origins NED (k, 3), unit directions NED (k, 3), max range) -> ranges (k,), nan = no hit
    raycast: Callable[[np.ndarray, np.ndarray, float], np.ndarray]
    #: the world cameras and sonars render (:meth:`bulletrov.engines.base.Engine.render_world`); None on an
    #: engine without one
    render: "RenderWorld | None" = None
    mounts: dict[str, MountConfig] | None = None
    #: the CO's 13-state in the engine's native world ENU / body FLU frames, where the engine works in
    #: them (Bullet: pose and velocity sensors then read it through the ENU->NED modifiers, as MORSE's
    #: do); None where the engine is NED already (the reference engine)
    state_enu: Callable[[], np.ndarray] | None = None
    #: the own vehicle's hull as a box (lowest, highest corner) [m], body FRD at the CO (the URDF's
    #: collision boxes, :func:`bulletrov.urdf_geometry.hull_box_frd`); None when unknown
    hull_frd: tuple[np.ndarray, np.ndarray] | None = None


class Sensor:
    """Base class of every sensor type: ``type_name``, a ``Config`` (:class:`SensorConfig` plus its keys),
    ``outputs`` (checked when the class is defined), ``default_noise`` and :meth:`truth`."""

    type_name: ClassVar[str] = ""
    Config: ClassVar[type[SensorConfig]] = SensorConfig
    outputs: ClassVar[tuple[Output, ...]] = ()
    #: extra validity columns besides ``valid`` (e.g. per DVL beam): name -> size
    validity: ClassVar[dict[str, int]] = {}
    default_noise: ClassVar[dict[str, dict[str, Any]]] = {}
    #: outputs that are angles: noise is wrapped back into (-pi, pi]
    angles: ClassVar[tuple[str, ...]] = ()
    #: the sensor delivers measurement rows (``DIR/sensors/NAME.csv``); a camera writes frames instead
    has_rows: ClassVar[bool] = True
    #: where a run folder has the images of an imaging sensor (camera frames, sonar images)
    files_folder: ClassVar[str] = "camera"

    def __init_subclass__(cls, **kwargs: object) -> None:
        super().__init_subclass__(**kwargs)
        if not isinstance(cls.outputs, tuple) or not all(isinstance(o, Output) for o in cls.outputs):
            raise TypeError(f"{cls.__name__}.outputs must be a tuple of Output")
        names = [o.name for o in cls.outputs]
        if len(set(names)) != len(names):
            raise TypeError(f"{cls.__name__}.outputs has duplicate names")
        unknown = set(cls.default_noise) - set(names)
        if unknown:
            raise TypeError(f"{cls.__name__}.default_noise names unknown outputs {sorted(unknown)}")

    def __init__(self, cfg: SensorConfig, name: str, ctx: SensorContext, dt: float) -> None:
        self.cfg = cfg
        self.name = name
        self.ctx = ctx
        self.period_steps = max(1, int(round(1.0 / (cfg.rate * dt))))
        mount = cfg.mount
        if isinstance(mount, str):
            mount = (ctx.mounts or {})[mount]
        mount = mount or self.default_mount(ctx)
        self.mount_position = np.array(mount.position, dtype=float)
        e = np.radians(mount.euler_deg)
        self.r_body_sensor = quat_to_rotation(quat_from_euler(float(e[0]), float(e[1]), float(e[2])))
        self.rng = np.random.default_rng([int(ctx.seed), zlib.crc32(name.encode())])
        self._chains = {o.name: self._field_chain(o, cfg, dt) for o in self.outputs}
        self._dropouts = [Dropout(f.start, _end(f.end)) for f in cfg.faults if f.type == "dropout"]
        self._delay: deque[tuple[float, dict[str, np.ndarray], dict[str, Any]]] = deque()
        self.count = 0  #: measurements (frames) delivered so far
        #: an imaging sensor keeps its frames in memory (a camera's ``frames``): no run folder takes them
        self.keep_frames = True
        #: the newest delivered measurement: (time it was taken, {output: value}, valid), for the control
        #: bus; with a latency it arrives that much later
        self.last_delivered: tuple[float, dict[str, np.ndarray], bool] | None = None

    # -- configuration ------------------------------------------------------------------------------
    @property
    def inside_hull(self) -> bool:
        """The sensor's origin lies inside its own vehicle's hull (strictly: on its surface is outside).
        An imaging sensor there sees out as through a window of its housing: its own vehicle is not in
        its images (docs/sensors.md, "Mounts inside the hull")."""
        hull = self.ctx.hull_frd
        if hull is None:
            return False
        return bool(np.all(hull[0] < self.mount_position) and np.all(self.mount_position < hull[1]))

    def default_mount(self, ctx: SensorContext) -> MountConfig:
        """The vehicle's mount named after the sensor type, else the CO."""
        return (ctx.mounts or {}).get(self.type_name, MountConfig())

    def _noise_spec(self, cfg: SensorConfig, field: str) -> NoiseSpec:
        if isinstance(cfg.noise, NoiseSpec):
            return cfg.noise
        if isinstance(cfg.noise, dict) and field in cfg.noise:
            return cfg.noise[field]
        return NoiseSpec.model_validate(self.default_noise.get(field, {}))

    def noise_variance(self, field: str) -> np.ndarray:
        """Per-component variance of the white noise configured on ``field`` (std^2, or density^2 rate),
        as a ROS covariance reports it; biases and random walks are not in it."""
        out = next(o for o in self.outputs if o.name == field)
        spec = self._noise_spec(self.cfg, field)
        std = spec.density * math.sqrt(self.cfg.rate) if spec.density is not None else spec.std
        return np.broadcast_to(np.asarray(std, dtype=float) ** 2, out.shape).astype(float)

    def take_frame(self) -> tuple[float, np.ndarray, np.ndarray] | None:
        """An image taken by the last :meth:`sample` (t, RGB uint8 (h, w, 3), range [m]), once; None for
        sensors that take no images."""
        return None

    def take_message(self) -> tuple[float, dict[str, Any], bool] | None:
        """A message for the bus from a sensor without rows (a sonar's image), once after the
        :meth:`sample` that made it; None for the others (their rows go on the bus)."""
        return None

    def _field_chain(self, out: Output, cfg: SensorConfig, dt: float) -> list[Callable[..., np.ndarray]]:
        spec = self._noise_spec(cfg, out.name)
        std = spec.density * math.sqrt(cfg.rate) if spec.density is not None else spec.std
        noise = GaussianNoise(std, out.shape)
        chain: list[Callable[..., np.ndarray]] = []
        for f in cfg.faults:
            if f.type == "variance" and f.field in (None, out.name):
                chain.append(IncreasedVariance(noise, float(f.factor or 1.0), f.start, _end(f.end)))
        if np.any(np.asarray(spec.bias) != 0):
            chain.append(ConstantBias(spec.bias))
        if spec.random_walk > 0:
            chain.append(RandomWalkBias(spec.random_walk, out.shape))
        chain.append(noise)
        for f in cfg.faults:
            if f.type == "wild_points" and f.field in (None, out.name):
                chain.append(WildPoints(float(f.probability or 0.0), float(f.magnitude or 0.0), f.start, _end(f.end)))
        if spec.quantization > 0:
            chain.append(Quantization(spec.quantization))
        return chain

    # -- measuring ----------------------------------------------------------------------------------
    def truth(self, truth: Truth) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """(true value per output, validity: ``{"valid": bool, ...}``) at this instant."""
        raise NotImplementedError

    def due(self, k: int) -> bool:
        """Whether the sensor samples at physics step k."""
        return k % self.period_steps == 0

    def steps_to_next(self, k: int) -> int:
        """Steps from k to the next sample after k (>= 1): where the loop must stop next."""
        return self.period_steps - k % self.period_steps

    def close(self) -> None:
        """Release files or resources (cameras with video writers)."""

    def finish(self, folder: Path) -> None:
        """The end of a run whose outputs go to ``folder``: release the sensor's resources (a camera's
        render context)."""
        self.close()

    def sample(self, truth: Truth) -> list[float] | None:
        """Measure at ``truth.t``: modifiers on the true values, latency, dropout. Returns the CSV row of
        the measurement delivered now (None when none is: latency not yet passed, a dropout), which is
        then also :attr:`last_delivered`."""
        true, validity = self.truth(truth)
        for o in self.outputs:
            v = true.get(o.name)
            if v is None or np.shape(v) != o.shape:
                raise ValueError(f"sensor {self.name}: output {o.name!r} missing or not of shape {o.shape}")
        measured = {}
        for o in self.outputs:
            v = np.asarray(true[o.name], dtype=float)
            for mod in self._chains[o.name]:
                v = mod(truth.t, v, self.rng)
            if o.name in self.angles:
                v = (v + math.pi) % (2 * math.pi) - math.pi
            measured[o.name] = v
        # latency: deliver the measurement taken latency seconds ago
        self._delay.append((truth.t, measured, validity))
        while len(self._delay) > 1 and self._delay[1][0] <= truth.t - self.cfg.latency + 1e-12:
            self._delay.popleft()
        t_meas, measured, validity = self._delay[0]
        if t_meas > truth.t - self.cfg.latency + 1e-12:
            return None  # nothing old enough yet
        if any(d.drops(truth.t) for d in self._dropouts):
            return None
        self.last_delivered = (t_meas, measured, bool(validity.get("valid", True)))
        row = [truth.t]
        for o in self.outputs:
            row.extend(np.ravel(measured[o.name]).tolist())
        row.append(float(bool(validity.get("valid", True))))
        for key, size in self.validity.items():
            row.extend(np.ravel(validity[key]).astype(float).tolist()[:size])
        for o in self.outputs:
            row.extend(np.ravel(true[o.name]).tolist())
        self.count += 1
        return row

    # -- output -------------------------------------------------------------------------------------
    def header(self) -> list[str]:
        cols = ["t"]
        for o in self.outputs:
            cols += o.columns()
        cols.append("valid")
        for key, size in self.validity.items():
            cols += [f"{key}_{i + 1}" for i in range(size)] if size > 1 else [key]
        for o in self.outputs:
            cols += o.columns("true_")
        return cols
