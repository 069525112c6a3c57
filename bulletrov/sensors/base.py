"""Sensor base class: declared outputs (checked when the class is defined), a rate, modifiers."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, ClassVar

import numpy as np

from bulletrov.engines.base import Engine

FRAMES = ("ned", "frd", "enu", "flu", "none")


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


Modifier = Callable[[dict[str, np.ndarray]], dict[str, np.ndarray]]


class Sensor:
    """A sensor samples the engine every ``1 / rate`` s of simulated time (a multiple of the step).

    Subclasses declare ``outputs`` (a tuple of :class:`Output`) and implement :meth:`read`, which
    returns values in the engine's native frames; :meth:`measure` passes them through the modifiers
    and checks the result against the declaration.
    """

    outputs: ClassVar[tuple[Output, ...]] = ()

    def __init_subclass__(cls, **kwargs: object) -> None:
        super().__init_subclass__(**kwargs)
        if not isinstance(cls.outputs, tuple) or not all(isinstance(o, Output) for o in cls.outputs):
            raise TypeError(f"{cls.__name__}.outputs must be a tuple of Output")
        names = [o.name for o in cls.outputs]
        if len(set(names)) != len(names):
            raise TypeError(f"{cls.__name__}.outputs has duplicate names")

    def __init__(self, rate: float | None = None, modifiers: list[Modifier] | None = None) -> None:
        if rate is not None and rate <= 0:
            raise ValueError("sensor rate must be positive")
        self.rate = rate
        self.modifiers = list(modifiers or [])

    def read(self, engine: Engine) -> dict[str, np.ndarray]:
        raise NotImplementedError

    def measure(self, engine: Engine) -> dict[str, np.ndarray]:
        """Read, apply the modifiers, check names and shapes."""
        values = self.read(engine)
        for mod in self.modifiers:
            values = mod(values)
        for o in self.outputs:
            v = values.get(o.name)
            if v is None or np.shape(v) != o.shape:
                raise ValueError(f"{type(self).__name__}: output {o.name!r} missing or not of shape {o.shape}")
        return values
