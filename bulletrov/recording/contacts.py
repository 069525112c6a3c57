"""contacts.csv: every contact point of the vehicle with the world (written while the run goes), and
its summary."""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING, Any, Sequence

from bulletrov.observer import Observer, RunEnd

if TYPE_CHECKING:
    from bulletrov.observer import VehicleView

HEADER = ["t", "other_body", "north", "east", "down", "normal_force"]
Contact = tuple[float, str, float, float, float, float]


class ContactSummary:
    """Counts for summary.json: points, steps in contact, first contact time, bodies, the largest force."""

    def __init__(self) -> None:
        self.points = 0
        self.steps = 0
        self.first: float | None = None
        self.bodies: set[str] = set()
        self.max_force = 0.0
        self._last_t: float | None = None

    def add(self, contacts: Sequence[Contact]) -> None:
        for t, body, _, _, _, fn in contacts:
            self.points += 1
            if t != self._last_t:
                self.steps += 1
                self._last_t = t
            if self.first is None:
                self.first = t
            self.bodies.add(body)
            self.max_force = max(self.max_force, fn)

    def as_dict(self) -> dict[str, Any]:
        return {"points": self.points, "steps_in_contact": self.steps, "first_contact_t": self.first,
                "bodies": sorted(self.bodies), "max_normal_force": self.max_force}


class ContactsWriter(Observer):
    """Streams contacts.csv (unless ``path`` is None) and keeps its summary (:attr:`summary`)."""

    def __init__(self, path: Path | None) -> None:
        self.path = Path(path) if path is not None else None
        self.summary = ContactSummary()
        self._f: Any = None

    def on_start(self, sim: "VehicleView") -> None:
        self.summary = ContactSummary()
        if self.path is not None:
            self._f = open(self.path, "w")
            self._f.write(",".join(HEADER) + "\n")
        self._last = time.perf_counter()

    def on_contacts(self, sim: "VehicleView", contacts: list[Contact]) -> None:
        self.summary.add(contacts)
        if self._f is not None:  # t [s], other body, contact point on it (NED [m]), normal force [N]
            self._f.write("".join(f"{t:.10g},{body},{n:.10g},{e:.10g},{d:.10g},{fn:.10g}\n"
                                  for t, body, n, e, d, fn in contacts))
            if time.perf_counter() - self._last >= 0.5:
                self._f.flush()
                self._last = time.perf_counter()

    def on_end(self, sim: "VehicleView", end: RunEnd) -> None:
        if self._f is not None:
            self._f.close()
            self._f = None
