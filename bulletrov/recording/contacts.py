"""contacts.csv: every contact point of the vehicle with the world, and its summary."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any, Sequence

HEADER = ["t", "other_body", "north", "east", "down", "normal_force"]


def write_contacts(contacts: Sequence[tuple[float, str, float, float, float, float]], path: Path) -> None:
    """t [s], other body, contact point on it (NED [m]), normal force [N]; one row per contact point."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(HEADER)
        for t, body, n, e, d, fn in contacts:
            w.writerow([f"{t:.10g}", body, f"{n:.10g}", f"{e:.10g}", f"{d:.10g}", f"{fn:.10g}"])


def contact_summary(contacts: Sequence[tuple[float, str, float, float, float, float]]) -> dict[str, Any]:
    """Counts for summary.json: contact points, steps in contact, first contact time, bodies touched."""
    times = sorted({c[0] for c in contacts})
    return {
        "points": len(contacts),
        "steps_in_contact": len(times),
        "first_contact_t": times[0] if times else None,
        "bodies": sorted({c[1] for c in contacts}),
        "max_normal_force": max((c[5] for c in contacts), default=0.0),
    }
