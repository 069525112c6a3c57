"""The output folder of a run, of one vehicle or several (:func:`folder_observers`, the one way every
driver gets it). One vehicle: its :class:`~bulletrov.recording.outputs.RunFolder` writes ``DIR``.
Several: a ``RunFolder`` per vehicle in ``DIR/NAME/`` and, at the top (:class:`FleetFolder`),
``scenario.resolved.yaml``, ``contacts.csv`` (both bodies named), ``topics.mcap`` (the whole bus) and
``summary.json`` with an entry per vehicle."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml

from bulletrov.config import FleetScenario, Scenario
from bulletrov.observer import Observer, Rows, RunEnd
from bulletrov.recording.outputs import RunFolder, summary_head

if TYPE_CHECKING:
    from bulletrov.observer import RunView
    from bulletrov.world_run import FleetContact

HEADER = ["t", "body_a", "body_b", "north", "east", "down", "normal_force"]


def folder_observers(out: Path, scenario: Scenario | FleetScenario, plots: bool = True, overwrite: bool = False,
                     ) -> tuple[list[Observer], dict[str, list[Observer]]]:
    """The observers that write the run folder ``out``: (the run's, each vehicle's by name)."""
    if isinstance(scenario, FleetScenario):
        top, members = fleet_folders(out, scenario, plots=plots, overwrite=overwrite)
        return [top], {name: [m] for name, m in members.items()}
    return [], {scenario.vehicle.name: [RunFolder(out, scenario, plots=plots, overwrite=overwrite)]}


def fleet_folders(out: Path, scenario: FleetScenario, plots: bool = True,
                  overwrite: bool = False) -> tuple["FleetFolder", dict[str, RunFolder]]:
    """The fleet's observer for ``out`` and a :class:`RunFolder` per vehicle for ``out/NAME``."""
    kind = scenario.config.output.bag
    bag = None
    if kind != "none":  # one bag of every vehicle's topics (each under its namespace) in DIR
        from bulletrov.ros.bag import BagFile, BagRecorder

        bag = BagFile(out, kind)
        frames = {name: f"{member.config.ros.vehicle}/base_link" for name, member in scenario.members}
        recorders = {name: BagRecorder(out, member.config.ros, kind, file=bag) for name, member in scenario.members}
        for r in recorders.values():
            r.body_names = frames
    touch = len(scenario.members) > 1 and scenario.config.engine == "bullet"  # the vehicles can touch each other
    members = {name: RunFolder(out / name, member, plots=plots, bag=recorders[name] if bag is not None else None,
                               contacts=True if touch else None)
               for name, member in scenario.members}
    top = FleetFolder(out, scenario, members, overwrite, plots)
    for m in members.values():
        m.fleet = top
    if bag is not None:
        from bulletrov.ros.bag import FleetBag

        top.bag = FleetBag(bag)
    return top, members


class ContactPairs:
    """Counts of contacts per pair of bodies (summary.json)."""

    def __init__(self) -> None:
        self.pairs: dict[tuple[str, str], dict[str, Any]] = {}

    def add(self, contacts: list["FleetContact"]) -> None:
        for t, a, b, _, _, _, fn in contacts:
            entry = self.pairs.setdefault((a, b), {"points": 0, "first_contact_t": t, "max_normal_force": 0.0})
            entry["points"] += 1
            entry["max_normal_force"] = max(entry["max_normal_force"], fn)

    def as_list(self) -> list[dict[str, Any]]:
        return [{"body_a": a, "body_b": b, **v} for (a, b), v in self.pairs.items()]


#: fleets of up to this many vehicles have every pair's closest approach in summary.json, larger ones each one's
PAIRS_UP_TO = 12


class Separations:
    """The closest approaches of the vehicles' COs [m] and when: per pair (per vehicle beyond :data:`PAIRS_UP_TO`)."""

    def __init__(self, stride: int) -> None:
        self.stride = stride
        self.closest: dict[tuple[str, str], tuple[float, float]] = {}
        self._names: list[str] = []
        self._nearest: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None  #: per vehicle: distance, t, other

    def add(self, rows: dict[str, "Rows"]) -> None:
        names = list(rows)
        picked = {name: r.every(self.stride) for name, r in rows.items()}
        if len(names) > PAIRS_UP_TO:
            self._add_nearest(names, picked, rows[names[0]].dt)
            return
        for i, a in enumerate(names):
            steps, pa = picked[a]
            if not len(steps):
                return
            for b in names[i + 1:]:
                d = np.linalg.norm(pa[:, 0:3] - picked[b][1][:, 0:3], axis=1)
                j = int(np.argmin(d))
                best = self.closest.get((a, b))
                if best is None or d[j] < best[0]:
                    self.closest[(a, b)] = (float(d[j]), float(steps[j] * rows[a].dt))

    def _add_nearest(self, names: list[str], picked: dict[str, tuple[np.ndarray, np.ndarray]], dt: float) -> None:
        from scipy.spatial import cKDTree

        steps = picked[names[0]][0]
        if not len(steps):
            return
        if self._nearest is None:
            n = len(names)
            self._names = names
            self._nearest = (np.full(n, np.inf), np.zeros(n), np.zeros(n, dtype=int))
        best_d, best_t, best_j = self._nearest
        p = np.stack([picked[name][1][:, 0:3] for name in names], axis=1)  # (rows, vehicles, 3)
        for k, at in enumerate(p):
            d, j = cKDTree(at).query(at, k=2)
            closer = d[:, 1] < best_d  # (the first time of the closest approach, as for pairs)
            best_d[closer], best_t[closer], best_j[closer] = d[closer, 1], steps[k] * dt, j[closer, 1]

    def as_list(self) -> list[dict[str, Any]]:
        if self._nearest is not None:  # each vehicle's closest approach, the pair in list order, each pair once
            best_d, best_t, best_j = self._nearest
            seen: dict[tuple[int, int], dict[str, Any]] = {}
            for i in np.argsort(best_d, kind="stable"):
                a, b = sorted((int(i), int(best_j[i])))
                seen.setdefault((a, b), {"vehicle_a": self._names[a], "vehicle_b": self._names[b],
                                         "min_distance": float(best_d[i]), "t": float(best_t[i])})
            return list(seen.values())
        return [{"vehicle_a": a, "vehicle_b": b, "min_distance": d, "t": t} for (a, b), (d, t) in self.closest.items()]


class FleetFolder(Observer):
    """The top of a fleet's run folder (see the module docstring); the vehicles' folders are theirs."""

    def __init__(self, out: Path, scenario: FleetScenario, members: dict[str, RunFolder],
                 overwrite: bool = False, plots: bool = True) -> None:
        self.out = Path(out)
        self.scenario = scenario
        self.members = members
        self.overwrite = overwrite
        self.pairs = ContactPairs()
        self.topics: Observer | None = None
        wanted = scenario.config.output.topics
        if wanted:
            from bulletrov.recording.topics import TopicObserver

            self.topics = TopicObserver(self.out / "topics.mcap", ["*"] if wanted is True else list(wanted))
        self.bag: Observer | None = None  #: the fleet's one ROS bag (output.bag), opened and closed here
        self._f: Any = None
        self.summary: dict[str, Any] | None = None
        self.plots = plots
        self._plotter: Any = None  #: the PlotPool of a run going on

    def on_start(self, fleet: "RunView") -> None:  # type: ignore[override]
        from bulletrov.recording import folder

        folder.prepare(self.out, overwrite=self.overwrite)
        resolved = self.scenario.resolved()
        for entry in resolved["vehicles"]:  # the gains each vehicle's controllers derived
            control = fleet.vehicles[entry["name"]].control
            if control is not None and entry.get("control"):
                entry["control"]["modules"] = control.resolved_entries(entry["control"]["modules"])
        (self.out / "scenario.resolved.yaml").write_text(yaml.safe_dump(resolved, sort_keys=False))
        self.pairs = ContactPairs()
        first = next(iter(fleet.vehicles.values()))
        self.separations = Separations(first.stride)
        self._f = open(self.out / "contacts.csv", "w")
        self._f.write(",".join(HEADER) + "\n")
        self._last = time.perf_counter()
        if self.topics is not None:
            self.topics.on_start(fleet)  # type: ignore[arg-type]
        if self.bag is not None:
            self.bag.on_start(fleet)  # type: ignore[arg-type]
        self._plotter = None
        if self.plots:  # the vehicles' plots and fleet.png, on as many helpers as processors
            from bulletrov.recording import plot_process

            self._plotter = plot_process.PlotPool(len(self.members) + 1)  # matplotlib loads while the run goes

    def on_rows(self, fleet: "RunView", rows: dict[str, Rows]) -> None:  # type: ignore[override]
        self.separations.add(rows)

    def on_contacts(self, fleet: "RunView", contacts: list["FleetContact"]) -> None:  # type: ignore[override]
        self.pairs.add(contacts)
        self._f.write("".join(f"{t:.10g},{a},{b},{n:.10g},{e:.10g},{d:.10g},{fn:.10g}\n"
                              for t, a, b, n, e, d, fn in contacts))
        if time.perf_counter() - self._last >= 0.5:
            self._f.flush()
            self._last = time.perf_counter()

    def on_end(self, fleet: "RunView", end: RunEnd) -> None:  # type: ignore[override]
        from bulletrov.recording import folder

        try:
            if self._f is not None:
                self._f.close()
                self._f = None
            if self.topics is not None:
                self.topics.on_end(fleet, end)  # type: ignore[arg-type]
            if self.bag is not None:
                self.bag.on_end(fleet, end)  # type: ignore[arg-type]
            self.summary = {**summary_head(self.scenario.label, fleet, end),
                            "vehicles": {name: m.summary for name, m in self.members.items()},
                            "contacts": self.pairs.as_list(), "closest_approach": self.separations.as_list()}
            if end.max_lag is not None:
                self.summary["realtime"] = {"max_lag": end.max_lag}
            (self.out / "summary.json").write_text(json.dumps(self.summary, indent=2) + "\n")
            self._draw(end)
        finally:
            folder.release(self.out)

    def submit_plot(self, out: Path, label: str, result: Any) -> None:
        """A vehicle's plots, to the fleet's helpers (drawn by the end of :meth:`on_end`)."""
        if self._plotter is not None:
            self._plotter.submit(out, label, result)

    def _draw(self, end: RunEnd) -> None:
        """fleet.png from the vehicles' decimated rows (what their own plots draw), then every figure
        asked for waited for."""
        plotter, self._plotter = self._plotter, None
        if plotter is None:
            return
        results = {name: m.plot_data.result for name, m in self.members.items()
                   if m.plot_data is not None and m.plot_data.result is not None}
        if end.status != "reset" and results and all(r.data.shape[0] > 1 for r in results.values()):
            plotter.submit(self.out, self.scenario.file.name if self.scenario.file else self.scenario.label, results)
        plotter.wait()
