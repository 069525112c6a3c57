"""Typed models of world files (``worlds/NAME.yaml``): seabed, obstacles, rocks, pipelines."""

from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import AfterValidator, Field, model_validator

from bulletrov.fields import KeyProblem, Number, Positive, Seed, Strict, Vec2, Vec3, VecN


def _color(c: list[float]) -> list[float]:
    if len(c) not in (3, 4) or any(v < 0 or v > 1 for v in c):
        raise ValueError("expected 3 or 4 numbers in 0..1 (RGB or RGBA)")
    return c


Color = Annotated[VecN, AfterValidator(_color)]  #: RGB or RGBA in 0..1


class SeabedConfig(Strict):
    """``seabed:``. ``flat``: a horizontal bottom at ``depth``. ``heightmap``: a terrain from an image
    (8/16-bit grey PNG; brighter is shallower, mapped linearly onto ``depth_range``) or a ``.npy`` array
    (depths in metres, positive down; with ``depth_range`` it is rescaled onto it). Image row 0 is the
    northern edge, columns run east; ``center_ne`` puts the map's centre in the world."""

    type: Literal["flat", "heightmap"]
    depth: Number | None = Field(None, description="flat: depth of the bottom [m]")
    heightmap: str | None = None
    resolution: Number = Field(1.0, description="metres per pixel")
    depth_range: VecN | None = Field(None, description="[shallowest, deepest] depth [m]")
    center_ne: Vec2 = Field(default_factory=lambda: [0.0, 0.0])
    extent: Positive = Field(1000.0, description="flat: side of the square bottom [m]")
    color: Color = Field(default_factory=lambda: [1.0, 1.0, 1.0])
    texture: str | None = Field("sand.png", description="image tiled over the bottom (camera detail); null: none")
    texture_size: Number = Field(4.0, description="metres covered by one tile of the texture")
    visual_spacing: Number | None = Field(None, description="grid spacing of the terrain TinyRenderer draws [m] "
                                          "(default: coarse enough for about 70 x 70 vertices)")
    reflectivity: Number = Field(0.3, ge=0, le=1, description="acoustic (Lambertian) reflectivity for sonars")

    @model_validator(mode="after")
    def _check(self) -> "SeabedConfig":
        if self.type == "flat":
            if self.depth is None or self.depth <= 0:
                raise KeyProblem("depth", "a flat seabed needs a positive depth [m]")
            if self.heightmap is not None:
                raise KeyProblem("heightmap", "only for type: heightmap")
        else:
            if not self.heightmap:
                raise KeyProblem("heightmap", "type heightmap needs a heightmap file (PNG or .npy)")
            if self.resolution <= 0:
                raise KeyProblem("resolution", "must be positive")
        if self.depth_range is not None and (len(self.depth_range) != 2 or not 0 <= self.depth_range[0]
                                             < self.depth_range[1]):
            raise KeyProblem("depth_range", "expected [shallowest, deepest] with 0 <= shallowest < deepest")
        return self


class _Placed(Strict):
    position_ned: Vec3 = Field(description="centre [m]; with on_seabed, only north and east count")
    euler_deg: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    on_seabed: bool = Field(False, description="rest the object on the seabed at its north/east")
    color: Color = Field(default_factory=lambda: [0.45, 0.45, 0.45])
    name: str | None = None
    reflectivity: Number = Field(0.9, ge=0, le=1, description="acoustic (Lambertian) reflectivity for sonars")


class BoxObstacle(_Placed):
    type: Literal["box"]
    size: Vec3 = Field(description="edge lengths x y z in the object's FRD frame [m]")

    @model_validator(mode="after")
    def _check_size(self) -> "BoxObstacle":
        if any(s <= 0 for s in self.size):
            raise KeyProblem("size", "must be positive")
        return self


class CylinderObstacle(_Placed):
    type: Literal["cylinder"]
    radius: Positive
    length: Positive = Field(description="along the object's x axis (forward) [m]")


class SphereObstacle(_Placed):
    type: Literal["sphere"]
    radius: Positive


class MeshObstacle(_Placed):
    type: Literal["mesh"]
    file: str = Field(description="Wavefront .obj, relative to the world file")
    scale: Number = 1.0


Obstacle = Union[BoxObstacle, CylinderObstacle, SphereObstacle, MeshObstacle]


class RocksConfig(Strict):
    """Rocks scattered on the seabed (a seeded, reproducible layout)."""

    count: int = Field(ge=0)
    seed: Seed = 0
    radius: VecN = Field(default_factory=lambda: [0.3, 1.2], description="[min, max] [m]")
    area_ne: list[VecN] = Field(description="[[north_min, east_min], [north_max, east_max]]")
    color: Color = Field(default_factory=lambda: [0.36, 0.34, 0.31])
    reflectivity: Number = Field(0.6, ge=0, le=1, description="acoustic (Lambertian) reflectivity for sonars")

    @model_validator(mode="after")
    def _check(self) -> "RocksConfig":
        if len(self.radius) != 2 or not 0 < self.radius[0] <= self.radius[1]:
            raise KeyProblem("radius", "expected [min, max] with 0 < min <= max")
        if len(self.area_ne) != 2 or any(len(p) != 2 for p in self.area_ne):
            raise KeyProblem("area_ne", "expected [[north_min, east_min], [north_max, east_max]]")
        return self


class PipelineConfig(Strict):
    """A pipeline lying on the seabed along a polyline."""

    points_ne: list[VecN] = Field(description="polyline vertices [[north, east], ...]")
    diameter: Positive = 0.5
    color: Color = Field(default_factory=lambda: [0.75, 0.42, 0.12])
    name: str = "pipeline"
    reflectivity: Number = Field(0.9, ge=0, le=1, description="acoustic (Lambertian) reflectivity for sonars")

    @model_validator(mode="after")
    def _check(self) -> "PipelineConfig":
        if len(self.points_ne) < 2 or any(len(p) != 2 for p in self.points_ne):
            raise KeyProblem("points_ne", "expected at least 2 points [north, east]")
        return self


class WorldConfig(Strict):
    """A world file: optional seabed, obstacles, rocks and pipelines. ``open_water`` has none."""

    name: str
    description: str = ""
    seabed: SeabedConfig | None = None
    obstacles: list[Obstacle] = Field(default_factory=list)
    rocks: RocksConfig | None = None
    pipelines: list[PipelineConfig] = Field(default_factory=list)

    def obstacle_name(self, i: int) -> str:
        """The name of obstacle ``i`` in contact logs."""
        ob = self.obstacles[i]
        return ob.name or f"{ob.type}_{i}"

    def pipeline_name(self, k: int) -> str:
        """The name of pipeline ``k`` in contact logs."""
        name = self.pipelines[k].name
        return f"{name}_{k}" if len(self.pipelines) > 1 else name

    def body_names(self) -> set[str]:
        """Every name a static body of this world can have in contact logs (seabed, obstacles, rocks,
        pipelines)."""
        names = {"seabed"} if self.seabed is not None else set()
        names |= {self.obstacle_name(i) for i in range(len(self.obstacles))}
        names |= {f"rock_{i}" for i in range(self.rocks.count if self.rocks is not None else 0)}
        return names | {self.pipeline_name(k) for k in range(len(self.pipelines))}
