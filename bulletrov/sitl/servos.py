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
        # SITL's PWM values are whole microseconds (uint16): each thruster's signed command at every one
        # of 0..3000 us, so that a frame's map is one list look-up per thruster (0 us, a servo not in
        # use: stop; a thruster no servo drives reads servo 0 through a table of zeros)
        us = np.arange(PWM_TABLE_US, dtype=float)
        table = np.interp(us, self.pwm_us, self.command)
        table[0] = 0.0
        zeros = [0.0] * PWM_TABLE_US
        plan: list[tuple[int, list[float]]] = [(0, zeros)] * self.n_thrusters
        for servo, thruster, sign in zip(self.servo.tolist(), self.thruster.tolist(), self.sign.tolist()):
            plan[thruster] = (servo, (sign * table + 0.0).tolist())  # (+ 0.0: no -0.0)
        object.__setattr__(self, "_plan", tuple(plan))

    def commands(self, pwm: np.ndarray | tuple[int, ...]) -> np.ndarray:
        """(n_thrusters,) commands from the servo PWM values [us] (a servo at 0, not in use: stop)."""
        return np.array(self.command_list(tuple(int(p) for p in pwm)))

    def command_list(self, pwm: tuple[int, ...], first: int = 0) -> list[float]:
        """:meth:`commands` as a list, from ``pwm[first:]`` (a servo packet's unpacked fields as they
        are: no copy, no array)."""
        try:
            return [table[pwm[first + servo]] for servo, table in self._plan]  # type: ignore[attr-defined]
        except IndexError:  # a PWM beyond the table (uint16 up to 65535 us): interpolated, held at the end
            out = []
            for thruster in range(self.n_thrusters):
                hit = np.flatnonzero(self.thruster == thruster)
                if hit.size == 0:
                    out.append(0.0)
                    continue
                p = pwm[first + int(self.servo[hit[0]])]
                out.append(0.0 if p == 0 else float(self.sign[hit[0]] * np.interp(p, self.pwm_us, self.command)))
            return out

    @property
    def servos_needed(self) -> int:
        """The highest servo output mapped (1-based): a 16-output packet must reach it."""
        return int(self.servo.max()) + 1 if self.servo.size else 0
