"""A progress bar on stderr for runs that take more than 2 s of wall time (tqdm)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from bulletrov.observer import Observer, RunEnd, Rows

if TYPE_CHECKING:
    from bulletrov.observer import VehicleView


class ProgressBar(Observer):
    """Steps done out of the scenario's steps."""

    def __init__(self) -> None:
        self._bar: Any = None

    def on_start(self, sim: "VehicleView") -> None:
        from tqdm import tqdm

        self._bar = tqdm(total=sim.steps, unit="step", unit_scale=True, delay=2.0, mininterval=0.5, leave=False,
                         desc="simulating")

    def on_rows(self, sim: "VehicleView", rows: Rows) -> None:
        self._bar.update(len(rows))

    def on_end(self, sim: "VehicleView", end: RunEnd) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None
