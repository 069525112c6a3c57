"""ArduSub's servo outputs to the vehicle's thruster commands: which servo drives which thruster, with
what sign, through the ESC's PWM to command map. Pure arrays (the vehicle file's ``ardusub:`` section,
:mod:`bulletrov.config.ardusub`, gives the numbers)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

PWM_STOP_US = 1500.0
PWM_TABLE_US = 3001  #: PWM values 0..3000 us are looked up (a table per microsecond); others interpolated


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

    def __post_init__(self) -> None:
        # SITL's PWM values are whole microseconds (uint16): the table at every one of them, signed per
        # motor, so that a frame's map is a look-up (0, a servo not in use: stop)
        us = np.arange(PWM_TABLE_US, dtype=float)
        table = np.interp(us, self.pwm_us, self.command)
        table[0] = 0.0
        object.__setattr__(self, "_table", table.tolist())
        object.__setattr__(self, "_pairs", tuple(zip(self.servo.tolist(), self.thruster.tolist(),
                                                     self.sign.tolist())))

    def commands(self, pwm: np.ndarray | tuple[int, ...]) -> np.ndarray:
        """(n_thrusters,) commands from the servo PWM values [us] (a servo at 0, not in use: stop)."""
        table, last = self._table, PWM_TABLE_US - 1  # type: ignore[attr-defined]
        out = np.zeros(self.n_thrusters)
        for servo, thruster, sign in self._pairs:  # type: ignore[attr-defined]
            p = int(pwm[servo])
            out[thruster] = sign * (table[p] if 0 <= p <= last else float(np.interp(p, self.pwm_us, self.command)))
        return out

    @property
    def servos_needed(self) -> int:
        """The highest servo output mapped (1-based): a 16-output packet must reach it."""
        return int(self.servo.max()) + 1 if self.servo.size else 0
