"""Parameter models of the built-in control modules: the keys a scenario's module entry may carry
besides ``type, name, rate, inputs, outputs``, with their defaults. Unknown keys and bad values are
one-line configuration errors naming the key (``control.modules.3.lookahead: ...``).

A plug-in may declare its own ``Params`` model the same way (a :class:`bulletrov.fields.Strict`
subclass); without one it gets its entry's keys as a plain dict.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from bulletrov.fields import KeyProblem, NonNegative, Number, Positive, Strict, Vec2, Vec3, Vec4, _vector


class PathSpec(Strict):
    """``path:`` of a planner: the shape and its keys (unused keys of other shapes are allowed)."""

    type: Literal["straight", "sine", "lawn_mower", "spiral", "waypoints"]
    spacing: Positive = 2.0  #: [m] between generated waypoints
    count: Annotated[int, Field(ge=2)] | None = None  #: straight, sine, spiral: this many waypoints instead
    depth: Number | None = None  #: [m] NED down; default: the initial depth
    to_ned: Vec3 | None = None  #: straight: end point
    length: Positive | None = None  #: straight 50, sine 60, lawn mower 40 [m]
    amplitude: Number = 5.0  #: sine [m]
    wavelength: Positive = 30.0  #: sine [m]
    width: Number = 10.0  #: lawn mower: step between legs [m], + to starboard
    legs: Annotated[int, Field(ge=1)] = 4  #: lawn mower
    radius: Positive = 10.0  #: spiral [m]
    turns: Positive = 2.0  #: spiral
    depth_change: Number = 5.0  #: spiral [m] over all turns
    points: list[Annotated[list[float], _vector(None)]] | None = None  #: waypoints inline [[n, e, d], ...]
    file: str | None = None  #: waypoints CSV (north, east[, down]), relative to the scenario
    smoothing: Literal["none", "hermite", "arc"] = "none"
    turn_radius: Positive = 5.0  #: line-and-arc [m]

    @model_validator(mode="after")
    def _check(self) -> "PathSpec":
        if self.type == "waypoints" and self.points is None and self.file is None:
            raise KeyProblem("points", "waypoints need 'points' or 'file' (CSV of north,east[,down])")
        if self.points is not None and any(len(p) not in (2, 3) for p in self.points):
            raise KeyProblem("points", "each waypoint is [north, east] or [north, east, down]")
        return self


class PlannerParams(Strict):
    path: PathSpec


class WaypointPublisherParams(Strict):
    acceptance_radius: Positive = 2.0  #: R of eq. 4.22 [m]


class LosAParams(Strict):
    lookahead: Positive = 5.0  #: [m], Kp = 1 / lookahead (eq. 4.18)
    ki: NonNegative = 0.0  #: integral gain [1/(m s)]
    integral_limit: Positive = 1.0  #: |ki int e| bound
    kd: NonNegative = 0.0  #: cross-track damping [s/m]
    speed: NonNegative = 0.5  #: desired surge speed [m/s]
    acceptance_radius: Positive = 2.0  #: [m] the last waypoint counts as reached inside it


class LosBParams(LosAParams):
    sideslip: bool = True  #: compensate the sideslip (eq. 4.20-4.21)
    sideslip_filter: NonNegative = 20.0  #: time constant of the sway filter [s]; 0: instantaneous
    skid_model: bool = True  #: predict the turning skid with the vehicle's sway model (not learned as drift)
    skid_feedforward: NonNegative = 0.3  #: fraction of the predicted skid compensated at once
    #: auto: the navigation's current when it has one (an EKF with a DVL water track), else the sway filter
    sideslip_source: Literal["auto", "sway"] = "auto"


class DpGains(Strict):
    """Per axis north, east, down, heading. A key left out is derived from the vehicle model
    (:mod:`bulletrov.control.tuning`, by the ``design`` section); a key given wins."""

    kp: Vec4 | None = None  #: [N/m, N/m, N/m, N m/rad]
    kd: Vec4 | None = None  #: [N s/m, ..., N m s/rad] (on the body velocities u, v, w, r)
    ki: Vec4 | None = None  #: [N/(m s), ..., N m/(rad s)]
    integral_limit: Vec4 | None = None  #: |ki int e| bound [N, N m]


class AttitudeGains(Strict):
    """Roll and pitch held level (setpoint 0), per axis roll, pitch; a key left out is derived from the
    vehicle model (0 about an axis the thrusters cannot turn, such as Minerva's pitch)."""

    kp: Vec2 | None = None  #: [N m/rad]
    kd: Vec2 | None = None  #: [N m s/rad] on the body rates p, q
    ki: Vec2 | None = None  #: [N m/(rad s)]
    limit: Vec2 | None = None  #: |ki int e| bound [N m]


class Design(Strict):
    """What the derived gains are placed for (pole placement on the linearised model of each axis)."""

    #: zeta of the dominant pole pair: 1, critically damped (a setpoint is approached without overshoot
    #: from the PD pair; the integrator's zero adds a little)
    damping_ratio: Positive = 1.0
    integral_ratio: Annotated[Number, Field(gt=0, le=1)] = 0.1  #: w_i / w_n: the integral pole a decade below
    #: share of an axis' thrust that a design step may ask for: the rest is left for the disturbance
    #: (current drag, buoyancy), the other axes that share the thrusters and the derivative term
    thrust_share: Annotated[Number, Field(gt=0, le=1)] = 0.5
    position_step: Positive = 1.0  #: design step of a position or depth error [m]
    heading_step_deg: Positive = 45.0  #: design step of a heading error [deg]
    attitude_step_deg: Positive = 10.0  #: design step of a roll or pitch error [deg]
    integral_share: Annotated[Number, Field(gt=0, le=1)] = 0.3  #: |ki int e| bound as a share of the thrust
    #: [m/s] speed at which the quadratic damping is linearised (slope d_l + 2 d_q speed); 0: at rest,
    #: the least damping the vehicle has, so motion or current only add to the designed damping
    speed: NonNegative = 0.0


class DpSetpoint(Strict):
    position_ned: Vec3 | None = None  #: default: the initial position
    heading_deg: Number | None = None  #: default: the initial heading
    #: hold the position and heading the vehicle has when the thrusters switch to this controller
    hold_at_switch: bool = False

    @model_validator(mode="after")
    def _check(self) -> "DpSetpoint":
        if self.hold_at_switch and (self.position_ned is not None or self.heading_deg is not None):
            raise KeyProblem("hold_at_switch", "give either hold_at_switch or position_ned / heading_deg")
        return self


class DpParams(Strict):
    gains: DpGains = Field(default_factory=DpGains)
    attitude: AttitudeGains = Field(default_factory=AttitudeGains)
    design: Design = Field(default_factory=Design)
    setpoint: DpSetpoint = Field(default_factory=DpSetpoint)
    #: [N] smaller thruster shares are switched off and re-allocated; default: derived from the thrusters
    #: (:func:`bulletrov.control.tuning.min_thrust`)
    min_thrust: NonNegative | None = None



class DepthGains(Strict):
    """A key left out is derived from the vehicle model (the controller's ``design``)."""

    kp: NonNegative | None = None  #: [N / m] (heading: [N m / rad])
    ki: NonNegative | None = None  #: [N / (m s)] (heading: [N m / (rad s)])
    #: [N s / m] on the heave velocity w (0: the thesis' PI, eq. 4.27; heading: [N m s / rad] on r)
    kd: NonNegative | None = None
    limit: NonNegative | None = None  #: |ki int e| bound [N] (heading: [N m])


class HeadingGains(DepthGains):
    band_deg: Positive = 10.0  #: integrate only within this heading error [deg]


class SpeedGains(Strict):
    kp: NonNegative | None = None  #: [N s / m]
    ki: NonNegative | None = None  #: [N / m]
    limit: NonNegative | None = None  #: [N]


class PathGains(Strict):
    heading: HeadingGains = Field(default_factory=HeadingGains)
    depth: DepthGains = Field(default_factory=DepthGains)
    speed: SpeedGains = Field(default_factory=SpeedGains)


class PathDesign(Design):
    #: [m/s] cruise speed at which the speed loop's damping is linearised; default: ``speed`` of the
    #: controller when given, else 0.5 (the LOS guidance's default speed)
    cruise_speed: Positive | None = None


class PathControllerParams(Strict):
    gains: PathGains = Field(default_factory=PathGains)
    attitude: AttitudeGains = Field(default_factory=AttitudeGains)
    design: PathDesign = Field(default_factory=PathDesign)
    speed: NonNegative | None = None  #: cap on the guidance's speed [m/s]
    #: [N] smaller thruster shares are switched off and re-allocated; default: derived from the thrusters
    min_thrust: NonNegative | None = None


class PilotStep(Strict):
    """From ``t`` on, these sticks (each in [-1, 1]; a stick not named is centred)."""

    t: NonNegative
    forward: Annotated[Number, Field(ge=-1, le=1)] = 0.0
    lateral: Annotated[Number, Field(ge=-1, le=1)] = 0.0
    throttle: Annotated[Number, Field(ge=-1, le=1)] = 0.0
    yaw: Annotated[Number, Field(ge=-1, le=1)] = 0.0


class PilotParams(Strict):
    schedule: list[PilotStep] = Field(default_factory=list)  #: sticks over time (centred before the first)


class HoldGains(Strict):
    """A key left out is derived from the vehicle model (the module's ``design``)."""

    kp: NonNegative | None = None
    kd: NonNegative | None = None
    ki: NonNegative | None = None
    limit: NonNegative | None = None  #: |ki int e| bound [N or N m]


class ArduSubGains(Strict):
    depth: HoldGains = Field(default_factory=HoldGains)  #: [N/m, N s/m, N/(m s)]
    heading: HoldGains = Field(default_factory=HoldGains)  #: [N m/rad, N m s/rad, N m/(rad s)]
    roll: HoldGains = Field(default_factory=HoldGains)
    pitch: HoldGains = Field(default_factory=HoldGains)


class ArduSubParams(Strict):
    #: manual: sticks straight to the mixer; stabilize: level roll and pitch, heading hold while the yaw
    #: stick is centred; alt_hold: stabilize plus depth hold while the throttle stick is centred
    mode: Literal["manual", "stabilize", "alt_hold"] = "alt_hold"
    #: per thruster (roll, pitch, yaw, throttle, forward, lateral) factors; default: ArduSub's
    #: vectored_6dof frame (the BlueROV2 Heavy, 8 thrusters)
    factors: list[Annotated[list[float], _vector(6)]] | None = None
    #: per thruster +1 / -1 (ArduSub's MOT_n_DIRECTION); default: the sign that makes each thruster push
    #: the way its factors say, from the vehicle's allocation matrix
    directions: list[Literal[-1, 1]] | None = None
    #: the mixer's output is a share of each thruster's thrust, turned into the command through the
    #: vehicle's thrust model (ArduSub's thrust linearisation); false: the output is the command itself
    #: (PWM = 1500 + 400 c us; for an RPM vehicle c x max RPM)
    linearise_thrust: bool = True
    deadzone: Annotated[Number, Field(ge=0, lt=1)] = 0.05  #: a stick within +-this counts as centred
    yaw_rate_deg: Positive = 45.0  #: [deg/s] yaw rate at full yaw stick
    gains: ArduSubGains = Field(default_factory=ArduSubGains)
    design: Design = Field(default_factory=Design)
    #: depth from this depth sensor topic (e.g. sensors/depth; the depth of its mount), else from ``nav``
    depth_sensor: str | None = None


class ProcessNoise(Strict):
    linear: Positive = 0.05  #: white acceleration driving u, v, w [m/s^2 / sqrt(Hz)]
    angular: Positive = 0.02  #: white angular acceleration driving p, q, r [rad/s^2 / sqrt(Hz)]
    current: Positive = 0.002  #: random walk of the current [m/s / sqrt(s)]


class EkfParams(Strict):
    sensors: list[str] = Field(default_factory=list)  #: sensor topics, e.g. sensors/pose
    process_noise: ProcessNoise = Field(default_factory=ProcessNoise)
    #: per sensor type and field, a std or one per component, e.g. {pose: {position: 0.2}};
    #: default: the filter's values (bulletrov.control.ekf_math.MODELS)
    measurement_std: dict[str, dict[str, Positive | list[Positive]]] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _check(self) -> "EkfParams":
        from bulletrov.control.ekf_math import MODELS

        for kind, fields in self.measurement_std.items():
            if kind not in MODELS:
                raise KeyProblem(f"measurement_std.{kind}", f"no such sensor type (has: {', '.join(MODELS)})")
            for name, std in fields.items():
                if name not in MODELS[kind]:
                    raise KeyProblem(f"measurement_std.{kind}.{name}", f"{kind} has: {', '.join(MODELS[kind])}")
                n = len(MODELS[kind][name][2])
                if isinstance(std, list) and len(std) != n:
                    raise KeyProblem(f"measurement_std.{kind}.{name}", f"expected one std or {n}")
        return self
