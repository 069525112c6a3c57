"""Designs of a sweep (pure): which runs a batch makes, and the stable key of each run.

A ``--vary`` is a list of values (``KEY=[v1, v2, ...]``, a grid axis) or a distribution sampled
``--samples N`` times (``KEY=uniform(a, b)``, ``KEY=normal(mu, sigma)``); the runs are the product of
the grid axes, the sample points and the seeds.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
from dataclasses import dataclass
from typing import Any, Iterator, Literal

import numpy as np
import yaml

from bulletrov.errors import ConfigError, excerpt
from bulletrov.fields import seed_problem
from bulletrov.yamlio import loads

#: most seeds one ``--seeds A-B`` may ask for
MAX_SEEDS = 100_000
#: most runs one sweep may plan
MAX_RUNS = 1_000_000
#: the sampling designs of ``--design``
DESIGNS = ("random", "lhs")

_DISTRIBUTION = re.compile(r"^\s*(uniform|normal)\s*\((.*)\)\s*$", re.S)


@dataclass(frozen=True)
class Distribution:
    """A range to sample one scenario key from: ``uniform(a, b)`` (a < b) or ``normal(mu, sigma)``."""

    kind: Literal["uniform", "normal"]
    a: float  #: lower bound (uniform) or mean (normal)
    b: float  #: upper bound (uniform) or standard deviation (normal)

    def from_unit(self, u: np.ndarray) -> np.ndarray:
        """Map points of the open unit interval onto the distribution (inverse CDF)."""
        if self.kind == "uniform":
            return self.a + (self.b - self.a) * u
        from scipy.stats import norm

        return norm.ppf(u, loc=self.a, scale=self.b)

    def describe(self) -> str:
        return f"{self.kind}({self.a:g}, {self.b:g})"


@dataclass(frozen=True)
class Vary:
    """One ``--vary``: a key and either its grid values or the distribution it is sampled from."""

    key: str
    values: list[Any] | None = None
    distribution: Distribution | None = None


def _parse_distribution(key: str, kind: str, args: str) -> Distribution:
    from bulletrov.config.randomize import law_numbers  # (here: the command line's parser imports this module
    # before it has chosen how the kernels run, and bulletrov.config loads them)

    try:
        a, b = law_numbers(kind, args)
    except ValueError as e:
        raise ConfigError(f"{e}, got {excerpt(f'{kind}({args})')}", "command line", f"--vary {key}") from None
    return Distribution(kind, a, b)  # type: ignore[arg-type]


def parse_vary(text: str) -> Vary:
    """``KEY=[v1, v2, ...]`` (a YAML list), ``KEY=uniform(a, b)`` or ``KEY=normal(mu, sigma)``."""
    if "=" not in text or not text.split("=", 1)[0].strip():
        raise ConfigError(f"expected KEY=[v1, v2, ...], KEY=uniform(a, b) or KEY=normal(mu, sigma), got "
                          f"{excerpt(text)}", "command line", "--vary")
    key, value = (s.strip() for s in text.split("=", 1))
    m = _DISTRIBUTION.match(value)
    if m:
        return Vary(key, distribution=_parse_distribution(key, m.group(1), m.group(2)))
    values = loads(value, "command line", f"--vary {key}")
    if not isinstance(values, list) or not values:
        raise ConfigError("expected a non-empty YAML list of values, uniform(a, b) or normal(mu, sigma)",
                          "command line", f"--vary {key}")
    return Vary(key, values=values)


def parse_seeds(text: str | None) -> list[int | None]:
    """``0-9`` or ``1,5,7`` -> seeds; None keeps the scenario's seed."""
    if text is None:
        return [None]
    try:
        if "-" in text:
            a, b = (int(x) for x in text.split("-", 1))
            if b - a >= MAX_SEEDS:
                raise ConfigError(f"{b - a + 1} seeds: more than {MAX_SEEDS} runs", "command line", "--seeds")
            seeds = list(range(a, b + 1))
        else:
            seeds = [int(x) for x in text.split(",")]
    except ValueError:
        seeds = []
    if not seeds:
        raise ConfigError(f"expected A-B (A <= B) or a comma-separated list of seeds, got {excerpt(text)}",
                          "command line", "--seeds")
    problem = seed_problem(min(seeds)) or seed_problem(max(seeds))
    if problem:
        raise ConfigError(problem, "command line", "--seeds")
    return list(seeds)


def unit_samples(design: str, samples: int, dims: int, seed: int) -> np.ndarray:
    """``samples`` x ``dims`` points in the open unit cube: independent uniform (``random``) or Latin hypercube."""
    if design == "random":
        rng = np.random.default_rng(seed)
        u = rng.random((samples, dims))
        return np.clip(u, np.finfo(float).tiny, None)  # never exactly 0: normal(...) maps it to -inf
    if design == "lhs":
        from scipy.stats import qmc

        return qmc.LatinHypercube(d=dims, rng=np.random.default_rng(seed)).random(samples)
    raise ValueError(f"unknown design {design!r}")


def dump(value: Any) -> str:
    """A value as the one-line YAML text of an override (and of its cell in batch.csv)."""
    return yaml.safe_dump(value, default_flow_style=True, width=10**6).strip().removesuffix("...").strip()


def run_key(overrides: list[str]) -> str:
    """A stable key of a run: a hash of its overrides (the varied values and the seed), 12 hex digits."""
    return hashlib.sha256(json.dumps(overrides).encode()).hexdigest()[:12]


@dataclass(frozen=True)
class Design:
    """What a sweep varies: ``--vary`` axes and ranges (``samples`` points by ``design``), and the seeds."""

    varies: tuple[Vary, ...]
    seeds: tuple[int | None, ...] = (None,)
    samples: int | None = None
    design: str = "lhs"
    seed: int = 0

    def __post_init__(self) -> None:
        sampled = [v.key for v in self.varies if v.distribution is not None]
        keys = [v.key for v in self.varies]
        dup = next((k for k in keys if keys.count(k) > 1), None)
        if dup is not None:
            raise ConfigError("the same key is varied twice", "command line", f"--vary {dup}")
        if sampled and self.samples is None:
            raise ConfigError(f"{sampled[0]} is sampled from a range: give the number of runs with --samples N",
                              "command line", "--samples")
        if self.samples is not None and not sampled:
            raise ConfigError("--samples needs a --vary KEY=uniform(a, b) or KEY=normal(mu, sigma) to sample",
                              "command line", "--samples")
        if self.design not in DESIGNS:
            raise ConfigError(f"expected one of {', '.join(DESIGNS)}, got {excerpt(self.design)}", "command line",
                              "--design")
        if self.size > MAX_RUNS:
            raise ConfigError(f"{self.size} runs: more than {MAX_RUNS}", "command line", "--vary")

    @property
    def size(self) -> int:
        """The number of runs."""
        grid = math.prod(len(v.values) for v in self.varies if v.values is not None)
        return grid * (self.samples or 1) * len(self.seeds)

    def _drawn(self) -> list[dict[str, float]]:
        """The sampled values of each sample point ({key: value}; one empty point without ranges)."""
        ranged = [v for v in self.varies if v.distribution is not None]
        if not ranged:
            return [{}]
        u = unit_samples(self.design, self.samples or 0, len(ranged), self.seed)
        cols = [v.distribution.from_unit(u[:, j]) for j, v in enumerate(ranged)]  # type: ignore[union-attr]
        return [{v.key: float(cols[j][i]) for j, v in enumerate(ranged)} for i in range(len(u))]

    def representatives(self, limit: int | None = None) -> list[tuple[dict[str, Any], int | None]]:
        """(values, seed) of runs showing every value the design gives each key (checking these checks it by
        its shape, not its product): the first run; each grid value with the other keys at their first (at
        most ``limit`` runs, long axes spread evenly); each range's extremes; the smallest and largest seed."""
        grid = [v for v in self.varies if v.values is not None]
        drawn = self._drawn()
        seed0 = self.seeds[0]
        first = {**{v.key: v.values[0] for v in grid}, **drawn[0]}  # type: ignore[index]
        extra: list[dict[str, Any]] = []
        for key in drawn[0]:
            column = [d[key] for d in drawn]
            extra += [{**first, key: min(column)}, {**first, key: max(column)}]
        seeds = sorted({s for s in self.seeds if s is not None})
        seeded = [(first, s) for s in (seeds[0], seeds[-1])] if seeds else []
        budget = (limit if limit is not None else math.inf) - 1 - len(extra) - len(seeded)
        picks: dict[str, list[int]] = {}
        for n, v in enumerate(sorted(grid, key=lambda v: len(v.values))):  # type: ignore[arg-type]
            others = len(v.values) - 1  # type: ignore[arg-type]
            k = int(max(0, min(others, budget // (len(grid) - n))))
            picks[v.key] = sorted({others - round(j * others / k) for j in range(k)}) if k else []  # 1..others
            budget -= k
        out = [(first, seed0)]
        for v in grid:
            out += [({**first, v.key: v.values[i]}, seed0) for i in picks[v.key]]  # type: ignore[index]
        out += [(p, seed0) for p in extra] + seeded
        order = [v.key for v in self.varies]
        return [({k: p[k] for k in order}, seed) for p, seed in out]

    def describe(self) -> dict[str, Any]:
        """The design as JSON for batch.json (what ``--resume`` checks it continues)."""
        return {"vary": {v.key: v.values if v.values is not None else v.distribution.describe()  # type: ignore[union-attr]
                         for v in self.varies},
                "seeds": list(self.seeds), "samples": self.samples,
                "design": self.design if self.samples else "grid",
                "design_seed": self.seed if self.samples else None, "runs": self.size}


@dataclass(frozen=True)
class PlannedRun:
    """One run of a sweep: its index, varied values, seed, overrides and stable key."""

    index: int
    values: dict[str, Any]
    seed: int | None
    overrides: tuple[str, ...]
    key: str


def _points(design: Design) -> Iterator[tuple[dict[str, Any], list[str]]]:
    """(values, their override texts) of every point of the design (the grid, then the samples)."""
    grid = [v for v in design.varies if v.values is not None]
    grid_text = [[f"{v.key}={dump(x)}" for x in v.values] for v in grid]  # type: ignore[union-attr]
    drawn = design._drawn()
    drawn_text: list[dict[str, str]] = []  # filled on the first pass over the samples
    order = [v.key for v in design.varies]
    for combo in itertools.product(*[range(len(v.values)) for v in grid]):  # type: ignore[arg-type]
        at = {v.key: (v.values[j], grid_text[a][j]) for a, (v, j) in enumerate(zip(grid, combo))}  # type: ignore[index]
        for i, d in enumerate(drawn):
            if i == len(drawn_text):
                drawn_text.append({k: f"{k}={dump(x)}" for k, x in d.items()})
            both = {**at, **{k: (x, drawn_text[i][k]) for k, x in d.items()}}
            yield {k: both[k][0] for k in order}, [both[k][1] for k in order]


def iter_plan(design: Design) -> Iterator[PlannedRun]:
    """Every run of the design, in a fixed order (grid, then samples, then seeds), made as asked for."""
    seeds = [(s, None if s is None else f"simulation.seed={s}") for s in design.seeds]
    index = 0
    for values, texts in _points(design):
        for seed, seed_text in seeds:
            overrides = texts + [seed_text] if seed_text is not None else texts
            yield PlannedRun(index, values, seed, tuple(overrides), run_key(overrides))
            index += 1


def plan(design: Design) -> list[PlannedRun]:
    """Every run of the design, in a fixed order (grid, then samples, then seeds)."""
    return list(iter_plan(design))
