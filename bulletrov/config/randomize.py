"""``randomize:`` of a scenario: vehicle parameters and the current drawn per episode (domain randomisation).

Each key takes a number (fixed), ``uniform(a, b)`` or ``normal(mu, sigma)`` (the forms of ``bulletrov
batch --vary``), or for a vector parameter a list of those, one per component (a single form is drawn
independently for each component)::

    randomize:
      mass: normal(0, 5)              # kg added to the mass (the weight follows)
      buoyancy: uniform(-5, 5)        # N added to the buoyancy
      added_mass_scale: uniform(0.8, 1.2)
      damping_scale: uniform(0.7, 1.3)  # linear and quadratic
      thruster_gain: normal(1, 0.05)  # factor on each thruster's thrust
      loss_forward: uniform(0.9, 1)   # factors on each thruster's thrust-loss factors theta
      loss_reverse: uniform(0.9, 1)
      cog_offset: [0, 0, uniform(-0.02, 0.02)]   # m added to the CG, body FRD
      current_ned: [uniform(-0.1, 0.1), uniform(-0.1, 0.1), 0]   # m/s added to the scenario's current

The batched vector environments draw them at each reset of a sub-environment (:mod:`bulletrov.gym.randomize`).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any, Literal, Union

from pydantic import field_validator

from bulletrov.fields import Strict

_FORM = re.compile(r"^\s*(uniform|normal)\s*\((.*)\)\s*$", re.S)


@dataclass(frozen=True)
class Draw:
    """One component's law: ``fixed`` (a = the value), ``uniform`` (a, b) or ``normal`` (mu = a, sigma = b)."""

    kind: Literal["fixed", "uniform", "normal"]
    a: float
    b: float = 0.0

    def describe(self) -> str:
        return f"{self.a:g}" if self.kind == "fixed" else f"{self.kind}({self.a:g}, {self.b:g})"


def law_numbers(kind: str, args: str) -> tuple[float, float]:
    """(a, b) of ``uniform(a, b)`` (a < b) or ``normal(mu, sigma)`` (sigma > 0) from the text between its
    parentheses; a ValueError naming the rule broken (``scenario randomize:`` and ``batch --vary``)."""
    try:
        nums = [float(x) for x in args.split(",")]
    except ValueError:
        nums = []
    if len(nums) != 2 or not all(math.isfinite(x) for x in nums):
        raise ValueError(f"expected {kind}({'a, b' if kind == 'uniform' else 'mu, sigma'}) with two finite numbers")
    a, b = nums
    if kind == "uniform" and not a < b:
        raise ValueError("uniform(a, b) needs a < b")
    if kind == "normal" and not b > 0:
        raise ValueError("normal(mu, sigma) needs sigma > 0")
    return a, b


def parse_draw(value: Any) -> Draw:
    """A number, ``uniform(a, b)`` (a < b) or ``normal(mu, sigma)`` (sigma > 0); ValueError otherwise."""
    if isinstance(value, bool):
        raise ValueError(f"expected a number, uniform(a, b) or normal(mu, sigma), got {value!r}")
    if isinstance(value, (int, float)):
        if not math.isfinite(value):
            raise ValueError(f"expected a finite number, got {value!r}")
        return Draw("fixed", float(value))
    if not isinstance(value, str):
        raise ValueError(f"expected a number, uniform(a, b) or normal(mu, sigma), got {value!r}")
    m = _FORM.match(value)
    if not m:
        raise ValueError(f"expected a number, uniform(a, b) or normal(mu, sigma), got {value!r}")
    kind = m.group(1)
    try:
        a, b = law_numbers(kind, m.group(2))
    except ValueError as e:
        raise ValueError(f"{e}, got {value!r}") from None
    return Draw(kind, a, b)  # type: ignore[arg-type]


#: the parameters, each with the size of its value: 1, 3, or "thrusters" (one per thruster)
PARAMETERS: dict[str, Union[int, str]] = {
    "mass": 1, "buoyancy": 1, "added_mass_scale": 1, "damping_scale": 1, "thruster_gain": "thrusters",
    "loss_forward": "thrusters", "loss_reverse": "thrusters", "cog_offset": 3, "current_ned": 3,
}
Value = Union[float, str, list[Union[float, str]]]


class RandomizeConfig(Strict):
    """``randomize:`` (see the module docstring); every key optional."""

    mass: Value | None = None
    buoyancy: Value | None = None
    added_mass_scale: Value | None = None
    damping_scale: Value | None = None
    thruster_gain: Value | None = None
    loss_forward: Value | None = None
    loss_reverse: Value | None = None
    cog_offset: Value | None = None
    current_ned: Value | None = None

    @field_validator("*", mode="after")
    @classmethod
    def _forms(cls, value: Any, info: Any) -> Any:
        if value is None:
            return value
        size = PARAMETERS[info.field_name]
        if isinstance(value, list):
            if size == 1:
                raise ValueError(f"takes one number or form, got a list of {len(value)}")
            if isinstance(size, int) and len(value) != size:
                raise ValueError(f"takes {size} components, got {len(value)}")
            for j, v in enumerate(value):
                try:
                    parse_draw(v)
                except ValueError as e:
                    raise ValueError(f"component {j}: {e}") from None
            return value
        parse_draw(value)
        return value

    def draws(self, n_thrusters: int) -> dict[str, list[Draw]]:
        """The laws of the keys given, per component ({name: [Draw, ...]}), in :data:`PARAMETERS` order;
        ValueError for a per-thruster list of the wrong length."""
        out: dict[str, list[Draw]] = {}
        for name, size in PARAMETERS.items():
            value = getattr(self, name)
            if value is None:
                continue
            n = n_thrusters if size == "thrusters" else int(size)
            if isinstance(value, list):
                if len(value) != n:
                    raise ValueError(f"randomize.{name}: takes {n} components (one per thruster), got {len(value)}")
                out[name] = [parse_draw(v) for v in value]
            else:
                out[name] = [parse_draw(value)] * n
        return out
