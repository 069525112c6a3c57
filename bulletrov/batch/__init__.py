"""Sweeps: one scenario over a design of overrides and seeds, run on Dask, summarised in one table.

A design is a grid of ``--vary KEY=[v1, v2, ...]`` values, ranges sampled ``--samples N`` times
(``KEY=uniform(a, b)``, ``KEY=normal(mu, sigma)``; random or Latin hypercube), and the seeds; every
run is validated before any is submitted. Each run is a pure task on a Dask worker (an embedded local
cluster, or an existing one with ``scheduler``); rows stream into ``DIR/batch.csv`` as runs finish,
so an interrupted sweep keeps them and ``resume`` runs only the missing ones. ``DIR/batch.json``
and ``DIR/batch_FIGURE.png`` report the sweep.

Modules: :mod:`~bulletrov.batch.design` (parsing, designs, run keys), :mod:`~bulletrov.batch.task`
(one run as a task), :mod:`~bulletrov.batch.table` (batch.csv, statistics), :mod:`~bulletrov.batch.report`
(batch.json, plots), :mod:`~bulletrov.batch.dask_exec` (the Dask glue), :mod:`~bulletrov.batch.sweep`
(the whole sweep).
"""

from __future__ import annotations

from bulletrov.batch.design import MAX_SEEDS, Design, Distribution, PlannedRun, Vary, parse_seeds, parse_vary, plan
from bulletrov.batch.sweep import SweepOutcome, run_batch
from bulletrov.batch.table import statistics
from bulletrov.batch.task import FIGURES, FINAL

__all__ = ["FIGURES", "FINAL", "MAX_SEEDS", "Design", "Distribution", "PlannedRun", "SweepOutcome", "Vary",
           "parse_seeds", "parse_vary", "plan", "run_batch", "statistics"]
