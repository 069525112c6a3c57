"""The scenario file: its sections as typed, strict models, and the loaded :class:`Scenario`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal, Union

from pydantic import AliasChoices, BeforeValidator, Field, model_validator

from bulletrov.config.catalog import SIMULATION_TOPICS, ControlPlan
from bulletrov.registry import ENGINES
from bulletrov.config.control import ControlConfig
from bulletrov.config.randomize import RandomizeConfig
from bulletrov.config.vehicle import VehicleConfig
from bulletrov.errors import excerpt
from bulletrov.fields import KeyProblem, NonNegative, Number, Positive, Seed, Strict, Vec3, Vec6, VecN
from bulletrov.ros.config import RosConfig
from bulletrov.sensors.config import SensorConfig
from bulletrov.world.config import WorldConfig


class GaussMarkovConfig(Strict):
    """A slowly varying part of the current (first-order Gauss-Markov per horizontal component)."""

    std: NonNegative = Field(description="stationary standard deviation per component [m/s]")
    time_constant: Positive = Field(description="correlation time T [s]")


class CurrentConfig(Strict):
    """A current varying with depth and time (``bulletrov.current``)."""

    profile: list[Vec3] | None = Field(None, description="rows [depth, north, east] (m, m/s), depths increasing")
    variation: GaussMarkovConfig | None = None
    update_period: Positive = Field(0.1, description="the engines hold the current this long [s]")

    @model_validator(mode="after")
    def _check(self) -> "CurrentConfig":
        if self.profile is not None:
            depths = [row[0] for row in self.profile]
            if not depths or any(b <= a for a, b in zip(depths, depths[1:])):
                raise KeyProblem("profile", "rows [depth, north, east] with depths increasing")
        return self


class EnvironmentConfig(Strict):
    water_density: Positive = 1025.0
    gravity: NonNegative = 9.81
    current_ned: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    current: CurrentConfig | None = None

    @model_validator(mode="after")
    def _check(self) -> "EnvironmentConfig":
        if self.current is not None and self.current.profile is not None and any(self.current_ned):
            raise KeyProblem("current_ned", "give either current_ned or current.profile")
        return self


class InitialConfig(Strict):
    position_ned: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 5.0])
    euler_deg: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    velocity_body: Vec6 = Field(default_factory=lambda: [0.0] * 6)


#: the smallest physics step [s] (100 kHz): the models (damping and thruster maps fitted at 10-100 Hz)
#: and the integrators are made for steps of milliseconds; below this a step is a mistake for 1e-3
MIN_DT = 1e-5
#: most rows one run may write per vehicle (timeseries.csv: about 3.2 GB for Minerva's 33 columns)
MAX_OUTPUT_ROWS = 10_000_000


class SimulationConfig(Strict):
    dt: Positive = 0.01
    duration: Positive = 30.0
    seed: Seed = 0
    integrator: Literal["euler", "rk4"] = Field("euler", description="reference engine only")

    @model_validator(mode="after")
    def _check(self) -> "SimulationConfig":
        if self.dt < MIN_DT:
            raise KeyProblem("dt", f"{self.dt:g} s is below the smallest physics step of {MIN_DT:g} s "
                             f"({1 / MIN_DT / 1e3:g} kHz) the models and integrators are made for")
        if self.duration / self.dt > 1e9:
            raise KeyProblem("duration", "more than 1e9 steps")
        return self


#: ``inputs.rpm`` may be written ``inputs.command``: the thruster command in the vehicle's unit (RPM for
#: the K_T model, the normalised command for the command model)
_COMMAND_KEY = AliasChoices("rpm", "command")


def _one_command_key(data: Any) -> Any:
    """Refuse ``rpm`` and ``command`` together (they are one key)."""
    if isinstance(data, dict) and "rpm" in data and "command" in data:
        raise KeyProblem("command", "give 'rpm' or 'command' (the same key: the thruster command), not both")
    return data


class ScheduleEntry(Strict):
    t: Number
    rpm: VecN | None = Field(None, validation_alias=_COMMAND_KEY)
    wrench_body: Vec6 | None = None
    _one_key = model_validator(mode="before")(_one_command_key)

    @model_validator(mode="after")
    def _check(self) -> "ScheduleEntry":
        if self.rpm is None and self.wrench_body is None:
            raise KeyProblem("rpm", "a schedule entry needs 'rpm' and/or 'wrench_body'")
        return self


class InputsConfig(Strict):
    rpm: VecN | None = Field(None, validation_alias=_COMMAND_KEY,
                             description="thruster commands: RPM (K_T model) or normalised (command model)")
    wrench_body: Vec6 | None = None
    _one_key = model_validator(mode="before")(_one_command_key)
    schedule: list[ScheduleEntry] = Field(default_factory=list)

    @model_validator(mode="after")
    def _check(self) -> "InputsConfig":
        ts = [e.t for e in self.schedule]
        if any(b <= a for a, b in zip(ts, ts[1:])):
            raise KeyProblem("schedule", "entries must have strictly increasing t")
        if ts and ts[0] < 0:
            raise KeyProblem("schedule", "t must not be negative")
        return self


def _topics(x: Any) -> bool | list[str]:
    if isinstance(x, bool) or (isinstance(x, list) and all(isinstance(t, str) and t for t in x)):
        return x
    raise ValueError(f"true, false or a list of topic names / shell patterns, got {excerpt(x)}")


class OutputConfig(Strict):
    rate: Positive | None = Field(None, description="rows per simulated second; default: every physics step")
    plots: bool = True
    topics: Annotated[Union[bool, list[str]], BeforeValidator(_topics)] = Field(
        False, description="record the control bus to topics.mcap: true for every topic, or a list of names / "
                           "shell patterns")
    bag: Literal["none", "ros1", "ros2"] = Field("none", description="record the ROS topics of the run: "
                                                 "ros1: run.bag, ros2: rosbag2/ (MCAP)")


#: the sections of one vehicle: with several vehicles (``vehicles:``) they go into each one's entry
VEHICLE_KEYS = ("vehicle", "initial", "inputs", "sensors", "actuators", "control")


class ScenarioConfig(Strict):
    """A scenario file."""

    vehicle: Union[str, dict[str, Any]] = "minerva"
    world: str = "open_water"
    engine: str = Field("bullet", description="an engine of bulletrov.registry.ENGINES")
    environment: EnvironmentConfig = Field(default_factory=EnvironmentConfig)
    initial: InitialConfig = Field(default_factory=InitialConfig)
    simulation: SimulationConfig = Field(default_factory=SimulationConfig)
    inputs: InputsConfig = Field(default_factory=InputsConfig)
    output: OutputConfig = Field(default_factory=OutputConfig)
    sensors: list[dict[str, Any]] = Field(default_factory=list, description="sensor entries (type, rate, ...)")
    actuators: list[dict[str, Any]] = Field(default_factory=list, description="force models besides the "
                                            "thrusters and the water: {type: tether, ...} or FILE.py:Class")
    control: ControlConfig | None = None
    ros: RosConfig = Field(default_factory=RosConfig, description="the ROS bridge (bulletrov ros, bags)")
    vehicles: list[dict[str, Any]] | None = Field(
        None, description="several vehicles in one world: entries {name, vehicle, initial, inputs, sensors, "
                          "actuators, control} (bulletrov.config.fleet); the sections of one vehicle then go there")
    randomize: RandomizeConfig | None = Field(
        None, description="vehicle parameters and current drawn per episode by the batched vector environments "
                          "(bulletrov.config.randomize)")

    @model_validator(mode="after")
    def _one_or_several(self) -> "ScenarioConfig":
        if self.vehicles is None and "vehicles" in self.model_fields_set:
            raise KeyProblem("vehicles", "expected a list of vehicle entries, got nothing")
        if self.vehicles is not None:
            given = [k for k in VEHICLE_KEYS if k in self.model_fields_set]
            if given:
                raise KeyProblem(given[0], "with 'vehicles:' this goes into each vehicle's entry")
            if not self.vehicles:
                raise KeyProblem("vehicles", "lists at least one vehicle")
        return self

    @model_validator(mode="after")
    def _output_size(self) -> "ScenarioConfig":
        """A run's log is at most MAX_OUTPUT_ROWS rows (a tiny dt at every step would write gigabytes)."""
        sim, rate = self.simulation, self.output.rate
        rows = sim.duration * rate if rate is not None else sim.duration / sim.dt
        if rows > MAX_OUTPUT_ROWS:
            every = f"{rate:g} rows/s" if rate is not None else f"every physics step of {sim.dt:g} s"
            raise KeyProblem("output.rate", f"{rows:.3g} rows of output ({sim.duration:g} s at {every}), more than "
                             f"the limit of {MAX_OUTPUT_ROWS:,}: give fewer rows per simulated second")
        return self

    @model_validator(mode="after")
    def _ros_feeds_the_bus(self) -> "ScenarioConfig":
        """Bus topics fed from ROS are published from outside the control system."""
        if self.control is not None and self.ros.subscribe:
            self.control.external = sorted({*self.control.external, *self.ros.subscribe})
        return self

    @model_validator(mode="after")
    def _check_engine(self) -> "ScenarioConfig":
        if self.engine not in ENGINES:
            raise KeyProblem("engine", ENGINES.unknown(self.engine))
        return self


class Scenario:
    """A loaded scenario: the validated file plus its resolved vehicle and world, and its entries
    checked by the catalog step (:mod:`bulletrov.config.catalog`)."""

    def __init__(self, config: ScenarioConfig, vehicle: VehicleConfig, world: WorldConfig,
                 file: Path | None, sensors: list[SensorConfig] | None = None,
                 actuators: list[tuple[type, dict[str, Any]]] | None = None,
                 plan: ControlPlan | None = None) -> None:
        self.config = config
        self.vehicle = vehicle
        self.world = world
        self.file = file
        self.sensors = sensors or []  #: validated sensor entries, each with its final name
        #: (Actuator class, its parameters) per ``actuators:`` entry, checked
        self.actuators = actuators or []
        #: the checked ``control:`` section (its modules, topics and reads from other vehicles); None without
        self.plan = plan

    @property
    def base_dir(self) -> Path | None:
        """The folder relative paths of the scenario resolve against (None for a scenario without a file)."""
        return self.file.parent if self.file is not None else None

    @property
    def topics(self) -> frozenset[str]:
        """The topics this vehicle's bus has (relative names): its modules', its sensors', the simulation's."""
        if self.plan is not None:
            return self.plan.topics
        return frozenset({SIMULATION_TOPICS[0], *(f"sensors/{s.name}" for s in self.sensors)})

    @property
    def label(self) -> str:
        return str(self.file) if self.file else "<scenario>"

    def resolved(self) -> dict[str, Any]:
        """The scenario with everything resolved (vehicle and world inline, defaults filled in)."""
        d = self.config.model_dump(mode="json")
        if d.get("randomize") is None:
            d.pop("randomize", None)
        else:
            d["randomize"] = {k: v for k, v in d["randomize"].items() if v is not None}
        d["vehicle"] = self.vehicle.model_dump(mode="json", exclude_none=True)
        d["vehicle"].pop("base", None)
        d["world"] = self.world.model_dump(mode="json")
        d["sensors"] = [c.model_dump(mode="json", exclude_none=True) for c in self.sensors]
        return d
