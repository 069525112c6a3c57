"""Typed models of the scenario's ``sensors:`` entries (common keys; each type adds its own)."""

from __future__ import annotations

from typing import Literal, Union

from pydantic import Field, model_validator

from bulletrov.fields import KeyProblem, NonNegative, NonNegativeScalarOrVec, Number, Positive, ScalarOrVec, Strict, \
    Vec3


class NoiseSpec(Strict):
    """Noise of one measured field. ``density`` [unit/sqrt(Hz)] gives std = density sqrt(rate)."""

    std: NonNegativeScalarOrVec = 0.0
    density: NonNegative | None = None
    bias: ScalarOrVec = 0.0
    random_walk: NonNegative = Field(0.0, description="bias random walk [unit/sqrt(s)]")
    quantization: NonNegative = 0.0


class FaultSpec(Strict):
    """``{type: dropout, start, end}``, ``{type: wild_points, probability, magnitude}``,
    ``{type: variance, start, factor}`` (the noise variance times ``factor`` from ``start`` on)."""

    type: Literal["dropout", "wild_points", "variance"]
    start: Number = 0.0
    end: Number | None = Field(None, description="end time [s] (none: until the end of the run)")
    probability: Number | None = None
    magnitude: Number | None = None
    factor: Number | None = None
    field: str | None = Field(None, description="wild_points/variance: only this field (default: all)")

    @model_validator(mode="after")
    def _check(self) -> "FaultSpec":
        if self.end is not None and self.end <= self.start:
            raise KeyProblem("end", "must be after start")
        if self.type == "dropout" and self.end is None:
            raise KeyProblem("end", "a dropout needs an end time")
        if self.type == "wild_points":
            if self.probability is None or not 0 <= self.probability <= 1:
                raise KeyProblem("probability", "wild_points needs a probability in 0..1")
            if self.magnitude is None or self.magnitude <= 0:
                raise KeyProblem("magnitude", "wild_points needs a positive magnitude")
        if self.type == "variance" and (self.factor is None or self.factor <= 0):
            raise KeyProblem("factor", "variance needs a positive factor (variance multiplier)")
        return self


class MountConfig(Strict):
    """Sensor pose on the vehicle: position [m] and zyx Euler angles [deg] of the sensor axes in body FRD."""

    position: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    euler_deg: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])


class SensorConfig(Strict):
    """Keys every sensor has. ``noise``: one spec for every field, or ``{field: spec}``."""

    type: str
    name: str | None = None
    rate: Positive = 10.0
    mount: Union[MountConfig, str, None] = None
    noise: Union[dict[str, NoiseSpec], NoiseSpec, None] = None
    latency: NonNegative = 0.0
    faults: list[FaultSpec] = Field(default_factory=list)

    @model_validator(mode="after")
    def _check_common(self) -> "SensorConfig":
        if self.name is not None and not self.name.replace("-", "_").isidentifier():
            raise KeyProblem("name", "letters, digits, '_' and '-' only")
        return self
