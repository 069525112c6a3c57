"""Sweeps: one scenario over a design of overrides and seeds, run on Dask, summarised in one table.

A design (grid values, sampled ranges, seeds) is checked before any run is submitted; each run is a pure
task on a Dask worker; rows stream into ``DIR/batch.csv`` as runs finish (``resume`` runs the missing
ones). Modules:
 :mod:`~bulletrov.batch.design` (parsing, designs, run keys), :mod:`~bulletrov.batch.task`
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
