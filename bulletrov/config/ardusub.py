"""The ``ardusub:`` section of a vehicle file: how ArduSub SITL's servo outputs drive the vehicle's
thrusters (``bulletrov sitl``, docs/ardusub.md).

ArduSub mixes its pilot and controller demands to motor outputs with the motor matrix of its frame
(``FRAME_CONFIG``, ArduPilot's ``AP_Motors6DOF::setup_motors``); motor n is servo output n. Which of
the vehicle's thrusters a servo drives, and whether a PWM above 1500 us pushes along that thruster's
positive direction (+1) or against it (-1), is the vehicle's wiring: ``servos``. The PWM to command
map is the thruster's ESC and motor (``pwm_to_command``: a table, linear between points, held
beyond the ends), in the vehicle's command unit (RPM for the ``kt`` model).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from bulletrov.fields import KeyProblem, Strict, VecN

#: ArduSub's FRAME_CONFIG values (AP_Motors6DOF.h, sub_frame_t) and each frame's motor count
FRAMES: dict[str, tuple[int, int]] = {
    "bluerov1": (0, 6), "vectored": (1, 6), "vectored_6dof": (2, 8), "vectored_6dof_90deg": (3, 8),
    "simplerov_3": (4, 3), "simplerov_4": (5, 4), "simplerov_5": (6, 5), "custom": (7, 8),
}
MAX_SERVOS = 32  #: SITL's JSON packet carries 16 servo outputs (32 with SERVO_32_ENABLE)


class ServoConfig(Strict):
    """One servo output (1-based, as SERVOn) driving one thruster (1-based, the vehicle's order)."""

    servo: int = Field(ge=1, le=MAX_SERVOS)
    thruster: int = Field(ge=1)
    sign: Literal[1, -1] = Field(description="+1: PWM > 1500 us pushes along the thruster's positive direction")


class PwmTable(Strict):
    """PWM [us] -> the thruster's command (the vehicle's unit), linear between points, held beyond."""

    pwm_us: VecN
    command: VecN

    @model_validator(mode="after")
    def _check(self) -> "PwmTable":
        if len(self.pwm_us) < 2 or len(self.pwm_us) != len(self.command):
            raise KeyProblem("command", f"{len(self.command)} commands for {len(self.pwm_us)} PWM values "
                                        "(need >= 2, one per point)")
        if any(b <= a for a, b in zip(self.pwm_us, self.pwm_us[1:])):
            raise KeyProblem("pwm_us", "must be strictly increasing")
        if float(np.interp(1500.0, self.pwm_us, self.command)) != 0.0:
            raise KeyProblem("command", "must be 0 at 1500 us (ArduSub's stop, and its output while disarmed)")
        return self


class ArduSubConfig(Strict):
    """A vehicle's ArduSub side (see the module docstring)."""

    frame: Literal[tuple(FRAMES)] = Field(description="ArduSub's FRAME_CONFIG by name")  # type: ignore[valid-type]
    params: str | None = Field(None, description="parameter file handed to SITL after its sub.parm "
                                                  "(relative to the vehicle file)")
    servos: list[ServoConfig]
    pwm_to_command: PwmTable

    @model_validator(mode="after")
    def _check(self) -> "ArduSubConfig":
        motors = FRAMES[self.frame][1]
        if len(self.servos) != motors:
            raise KeyProblem("servos", f"ArduSub's {self.frame} frame has {motors} motors: give one entry per "
                                       f"motor, got {len(self.servos)}")
        for key in ("servo", "thruster"):
            values = [getattr(s, key) for s in self.servos]
            twice = sorted({v for v in values if values.count(v) > 1})
            if twice:
                raise KeyProblem("servos", f"{key} {', '.join(map(str, twice))} listed more than once")
        return self

    @property
    def frame_config(self) -> int:
        """FRAME_CONFIG's value for :attr:`frame`."""
        return FRAMES[self.frame][0]
