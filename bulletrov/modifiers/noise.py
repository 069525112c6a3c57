"""Noise modifiers: constant bias, random-walk bias, white Gaussian noise, quantisation.

Each wraps a value and keeps the truth: ``modifier(t, value, rng) -> value`` with the sensor's own
``numpy.random.Generator``; state (the random-walk bias) lives in the modifier object.
"""

from __future__ import annotations

import math

import numpy as np


class ConstantBias:
    """value + bias (a scalar or one value per component)."""

    def __init__(self, bias: float | np.ndarray) -> None:
        self.bias = np.asarray(bias, dtype=float)

    def __call__(self, t: float, value: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        return value + self.bias


class RandomWalkBias:
    """value + b(t), where b is a random walk: b += N(0, (sigma sqrt(dt))^2) per sample.

    ``sigma`` in units per sqrt(s) (e.g. an accelerometer's bias instability / rate random walk).
    """

    def __init__(self, sigma: float, shape: tuple[int, ...]) -> None:
        self.sigma = float(sigma)
        self.bias = np.zeros(shape)
        self._t: float | None = None

    def __call__(self, t: float, value: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        if self._t is not None and t > self._t:
            self.bias = self.bias + rng.normal(0.0, self.sigma * math.sqrt(t - self._t), self.bias.shape)
        self._t = t
        return value + self.bias


class GaussianNoise:
    """value + N(0, std^2) per component; ``scale(t)`` multiplies the std (increased-variance faults)."""

    def __init__(self, std: float | np.ndarray, shape: tuple[int, ...]) -> None:
        self.std = np.broadcast_to(np.asarray(std, dtype=float), shape).copy()
        self.scale = 1.0

    def __call__(self, t: float, value: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        return value + rng.normal(0.0, 1.0, value.shape) * self.std * self.scale


class Quantization:
    """Round to a multiple of ``step`` (the sensor's resolution)."""

    def __init__(self, step: float) -> None:
        self.step = float(step)

    def __call__(self, t: float, value: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        return np.round(value / self.step) * self.step
