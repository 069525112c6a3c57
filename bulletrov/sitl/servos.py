"""ArduSub's servo outputs to the vehicle's thruster commands: which servo drives which thruster, with
what sign, through the ESC's PWM to command map. Pure arrays (the vehicle file's ``ardusub:`` section,
:mod:`bulletrov.config.ardusub`, gives the numbers)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

PWM_STOP_US = 1500.0


@dataclass(frozen=True)
class ServoMap:
    """``commands(pwm)``: the command of each thruster (the vehicle's unit, e.g. RPM) from the PWM
    [us] of each servo output.

    Attributes
    ----------
    servo, thruster
        (M,) 0-based servo output and thruster index of each mapped motor.
    sign
        (M,) +1 / -1: a PWM above 1500 us pushes along (+1) or against (-1) the thruster's positive
        direction.
    pwm_us, command
        The ESC's table: command at each PWM, linear between points, held beyond the ends (0 at 1500).
    n_thrusters
        The vehicle's thrusters (those no servo drives stay at 0).
    """

    servo: np.ndarray
    thruster: np.ndarray
    sign: np.ndarray
    pwm_us: np.ndarray
    command: np.ndarray
    n_thrusters: int

    def commands(self, pwm: np.ndarray | tuple[int, ...]) -> np.ndarray:
        """(n_thrusters,) commands from the servo PWM values [us] (a servo at 0, not in use: stop)."""
        p = np.asarray(pwm, dtype=float)[self.servo]
        p = np.where(p == 0.0, PWM_STOP_US, p)
        out = np.zeros(self.n_thrusters)
        out[self.thruster] = self.sign * np.interp(p, self.pwm_us, self.command)
        return out

    @property
    def servos_needed(self) -> int:
        """The highest servo output mapped (1-based): a 16-output packet must reach it."""
        return int(self.servo.max()) + 1 if self.servo.size else 0
