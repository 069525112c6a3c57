"""Fault modifiers (thesis section 2.4.2): wild points, increased variance from a time on, dropout.

Field-level faults act on a value like the noise modifiers; sample-level faults (dropout) decide
whether a sample is delivered at all.
"""

from __future__ import annotations

import math

import numpy as np

from bulletrov.modifiers.noise import GaussianNoise


class WildPoints:
    """With probability ``probability`` per sample, add an outlier of +-``magnitude`` (per component,
    random sign) on top of the value, within [start, end)."""

    def __init__(self, probability: float, magnitude: float, start: float = 0.0, end: float = math.inf) -> None:
        self.probability, self.magnitude = float(probability), float(magnitude)
        self.start, self.end = float(start), float(end)

    def __call__(self, t: float, value: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        hit = rng.random() < self.probability  # drawn every sample: the stream does not depend on t
        signs = rng.choice([-1.0, 1.0], size=value.shape)
        if hit and self.start <= t < self.end:
            return value + signs * self.magnitude
        return value


class IncreasedVariance:
    """Multiply the variance of a :class:`GaussianNoise` by ``factor`` within [start, end)."""

    def __init__(self, noise: GaussianNoise, factor: float, start: float, end: float = math.inf) -> None:
        self.noise, self.factor = noise, float(factor)
        self.start, self.end = float(start), float(end)

    def __call__(self, t: float, value: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        self.noise.scale = math.sqrt(self.factor) if self.start <= t < self.end else 1.0
        return value


class Dropout:
    """No sample is delivered within [start, end)."""

    def __init__(self, start: float, end: float) -> None:
        self.start, self.end = float(start), float(end)

    def drops(self, t: float) -> bool:
        return self.start <= t < self.end
