"""The output folder of a run (the files are listed in the README, "Outputs"), written while it goes.

:class:`RunFolder` is one observer made of the recorders a scenario asks for: ``scenario.resolved.yaml``
at the start; timeseries, sensor CSVs, contacts, current, topics and images streamed; ``summary.json``,
``path.csv`` and the plots (of at most ``PLOT_ROWS`` rows) at the end, also after an error or interrupt.
"""

from __future__ import annotations

import csv
import json
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any, Sequence

from bulletrov._jit import kernels_mode
from bulletrov.recording.contacts import ContactsWriter
from bulletrov.recording.csvfast import format_block
from bulletrov.recording.images import ImageFiles
from bulletrov.recording.metrics import ControlFigures
from bulletrov.recording.timeseries import TimeseriesWriter

import numpy as np
import yaml

from bulletrov.config import Scenario
from bulletrov.trace import ControlTrace
from bulletrov.observer import Observer, RunEnd, Rows
from bulletrov.result import ResultRecorder, final_state

if TYPE_CHECKING:
    from bulletrov.sensors.base import Sensor
    from bulletrov.observer import ClockView, VehicleView

PLOT_ROWS = 4000  #: rows the plots draw at most (a screen shows no more)


FLUSH_PERIOD = 0.5  #: [s] of wall time between writes to disk


class CsvStream:
    """A CSV file written while the run goes: numeric rows (``%.10g``), flushed every :data:`FLUSH_PERIOD`."""

    def __init__(self, path: Path, header: Sequence[str]) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._f = open(self.path, "wb")
        self._f.write((",".join(header) + "\n").encode())
        self._width = len(header)
        self._pending: list[Sequence[float]] = []
        self._last = time.perf_counter()
        self.rows = 0

    def append(self, row: Sequence[float]) -> None:
        self._pending.append(row)
        self.rows += 1
        if len(self._pending) >= 4096 or time.perf_counter() - self._last >= FLUSH_PERIOD:
            self.flush()

    def flush(self) -> None:
        if self._pending:
            self._f.write(format_block(np.array(self._pending, dtype=float).reshape(-1, self._width)))
            self._pending.clear()
        self._f.flush()
        self._last = time.perf_counter()

    def close(self) -> None:
        if not self._f.closed:
            self.flush()
            self._f.close()


class SensorFiles(Observer):
    """One CSV per sensor: t, measured outputs, validity, then the truth (``Sensor.header()``)."""

    def __init__(self, folder: Path) -> None:
        self.folder = Path(folder)
        self._streams: dict[str, CsvStream] = {}
        self.samples: dict[str, int] = {}  #: delivered samples (frames) per sensor, at the end

    def on_start(self, sim: "VehicleView") -> None:
        self._streams = {}
        self.samples = {}
        for s in sim.sensors:
            if s.has_rows:
                self._streams[s.name] = CsvStream(self.folder / "sensors" / f"{s.name}.csv", s.header())

    def on_sensor(self, sim: "VehicleView", sensor: "Sensor", row: list[float]) -> None:
        self._streams[sensor.name].append(row)

    def on_end(self, sim: "VehicleView", end: RunEnd) -> None:
        for stream in self._streams.values():
            stream.close()
        for s in sim.sensors:
            s.finish(self.folder)  # a camera's render context
            self.samples[s.name] = s.count


class CurrentWriter(Observer):
    """``current.csv``: t and the current NED at each update (varying currents only)."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.stream: Any = None

    def on_current(self, sim: "VehicleView", t: float, current_ned: np.ndarray) -> None:
        if self.stream is None:
            self.stream = CsvStream(self.path, ["t", "current_north", "current_east", "current_down"])
        self.stream.append((t, float(current_ned[0]), float(current_ned[1]), float(current_ned[2])))

    def on_end(self, sim: "VehicleView", end: RunEnd) -> None:
        if self.stream is not None:
            self.stream.close()
            self.stream = None


class RunFolder(Observer):
    """Everything ``bulletrov run --out DIR`` writes, as one observer (``out=None``: :attr:`summary` only)."""

    def __init__(self, out: Path | None, scenario: Scenario, plots: bool = True, overwrite: bool = False,
                 bag: Observer | None = None, contacts: bool | None = None) -> None:
        self.out = Path(out) if out is not None else None
        self.overwrite = overwrite  #: replace a non-empty folder that is not a bulletrov run
        self.scenario = scenario
        control = scenario.config.control is not None
        self.trace = ControlTrace() if control else None
        self.figures = ControlFigures(self.trace) if self.trace is not None else None
        self.timeseries: TimeseriesWriter | None = None
        self.sensor_files: SensorFiles | None = None
        self.images: ImageFiles | None = None
        if contacts is None:  # bodies to touch: the world's (one of several vehicles: the others too)
            w = scenario.world
            contacts = bool(w.seabed is not None or w.obstacles or w.rocks or w.pipelines)
        self.contacts = ContactsWriter(self.out / "contacts.csv" if self.out else None) if contacts else None
        self.current: CurrentWriter | None = None
        self.topics: Observer | None = None
        self.plot_data: ResultRecorder | None = None
        self.bag: Observer | None = bag  #: the ROS bag recorder (given: a fleet's, into its one bag)
        if self.out is not None:
            self.timeseries = TimeseriesWriter(self.out / "timeseries.csv", self.trace)
            self.sensor_files = SensorFiles(self.out) if scenario.sensors else None
            self.images = ImageFiles(self.out) if scenario.sensors else None
            self.current = CurrentWriter(self.out / "current.csv")
            wanted = scenario.config.output.topics
            if wanted and control:
                from bulletrov.recording.topics import TopicObserver

                self.topics = TopicObserver(self.out / "topics.mcap", ["*"] if wanted is True else list(wanted))
            if bag is None and scenario.config.output.bag != "none":
                from bulletrov.ros.bag import BagRecorder

                self.bag = BagRecorder(self.out, scenario.config.ros, scenario.config.output.bag)
            if plots:
                self.plot_data = ResultRecorder(max_rows=PLOT_ROWS, details=False, trace=self.trace)
        #: the parts in the order they hear each event (the trace first: the others read it)
        self.parts: list[Observer] = [p for p in (self.trace, self.figures, self.timeseries, self.sensor_files,
                                                  self.images, self.contacts, self.current, self.topics, self.bag,
                                                  self.plot_data)
                                      if p is not None]
        self.summary: dict[str, Any] | None = None
        #: the fleet's folder when this is one of its vehicles (its helpers draw this vehicle's plots)
        self.fleet: Any = None

    # -- the run ------------------------------------------------------------------------------------
    def on_start(self, sim: "VehicleView") -> None:
        if self.out is not None:
            from bulletrov.recording import folder

            folder.prepare(self.out, overwrite=self.overwrite)  # empty, locked (a second run is refused)
            resolved = self.scenario.resolved()
            if sim.control is not None and resolved.get("control"):  # the gains the controllers derived
                resolved["control"]["modules"] = sim.control.resolved_entries(resolved["control"]["modules"])
            (self.out / "scenario.resolved.yaml").write_text(yaml.safe_dump(resolved, sort_keys=False))
        self._plotter = None
        if self.plot_data is not None and self.fleet is None:  # (one of a fleet: the fleet's helpers draw)
            from bulletrov.recording import plot_process

            self._plotter = plot_process.take()  # imports matplotlib while the run goes
        self._last_row: np.ndarray | None = None
        self._rows = 0
        for p in self.parts:
            p.on_start(sim)

    def on_rows(self, sim: "VehicleView", rows: Rows) -> None:
        steps, data = rows.every(sim.stride)
        if len(steps):
            self._last_row = data[-1].copy()
            self._rows += len(steps)
        for p in self.parts:
            p.on_rows(sim, rows)

    def on_tick(self, sim: "VehicleView", t: float) -> None:
        for p in self.parts:
            p.on_tick(sim, t)

    def on_sensor(self, sim: "VehicleView", sensor: "Sensor", row: list[float]) -> None:
        self._tell("on_sensor", self.sensor_files, sim, sensor, row)

    def on_frame(self, sim: "VehicleView", sensor: "Sensor", frame: tuple[float, np.ndarray, np.ndarray]) -> None:
        self._tell("on_frame", self.images, sim, sensor, frame)

    def on_contacts(self, sim: "VehicleView", contacts: list[tuple[float, str, float, float, float, float]]) -> None:
        self._tell("on_contacts", self.contacts, sim, contacts)

    def on_current(self, sim: "VehicleView", t: float, current_ned: np.ndarray) -> None:
        self._tell("on_current", self.current, sim, t, current_ned)

    def _tell(self, hook: str, part: Observer | None, *args: Any) -> None:
        """``hook`` to the part that writes its file (where there is one), then to the ROS bag."""
        for p in (part, self.bag):
            if p is not None:
                getattr(p, hook)(*args)

    def on_end(self, sim: "VehicleView", end: RunEnd) -> None:
        failed: list[Exception] = []
        for p in self.parts:  # every part finishes its file, whatever another one did
            try:
                p.on_end(sim, end)
            except Exception as e:  # noqa: BLE001 - raised below, after the summary
                failed.append(e)
        try:
            self._write_end(sim, end)
        except Exception as e:  # noqa: BLE001
            failed.append(e)
        if self.out is not None:
            from bulletrov.recording import folder

            folder.release(self.out)
        if failed:
            raise failed[0]

    def _write_end(self, sim: "VehicleView", end: RunEnd) -> None:
        summary = self._summary(sim, end)
        self.summary = summary
        if self.out is None:
            return
        (self.out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        path = self.trace.path if self.trace is not None else None
        if path is not None:
            np.savetxt(self.out / "path.csv", np.asarray(path), fmt="%.10g", delimiter=",", header="north,east,down",
                       comments="")
        plotter, self._plotter = self._plotter, None
        result = self.plot_data.result if self.plot_data is not None else None
        if end.status != "reset" and result is not None and result.data.shape[0] > 1:
            label = self.scenario.file.name if self.scenario.file else self.scenario.label
            if sim.vehicle_names:  # one of several vehicles: say which
                label = f"{label}: {sim.name}"
            if self.fleet is not None:
                self.fleet.submit_plot(self.out, label, result)  # drawn beside the others, waited for by the fleet
            elif plotter is not None:
                plotter.draw(self.out, label, result)
        elif plotter is not None:
            plotter.close()

    # -- summary.json -------------------------------------------------------------------------------
    def _summary(self, sim: "VehicleView", end: RunEnd) -> dict[str, Any]:
        summary = summary_head(self.scenario.label, sim, end, vehicle=self.scenario.vehicle.name)
        summary["rows"] = self._rows
        summary["final_state"] = final_state(self._last_row, sim.layout) if self._last_row is not None else None
        if end.max_lag is not None:
            summary["realtime"] = {"max_lag": end.max_lag}
        if self.contacts is not None:
            summary["contacts"] = self.contacts.summary.as_dict()
        if self.sensor_files is not None:
            summary["sensors"] = {s.name: {"type": s.type_name, "samples": self.sensor_files.samples.get(s.name, 0)}
                                  for s in sim.sensors}
        if self.figures is not None:
            summary["control"] = self.figures.summary(sim)
        return summary


def summary_head(label: str, run: "ClockView", end: RunEnd, vehicle: str | None = None) -> dict[str, Any]:
    """The first entries of a summary.json, of one vehicle or a fleet: what ran, how it ended, its timing."""
    head: dict[str, Any] = {"scenario": label, "engine": run.engine_name}
    if vehicle is not None:
        head["vehicle"] = vehicle
    sim_time = end.steps * run.dt
    head.update({"status": end.status, "error": end.error, "seed": run.seed, "steps": end.steps, "dt": run.dt,
                 "simulated_time": sim_time, "wall_time": end.wall_time, "kernels": kernels_mode(),
                 "compile_time": end.compile_time,
                 "real_time_factor": sim_time / end.wall_time if end.wall_time > 0 else None,
                 "steps_per_second": end.steps / end.wall_time if end.wall_time > 0 else None})
    return head


def write_table(path: Path, rows: list[dict], digits: int = 10) -> None:
    """Rows of {column: value} as CSV (columns in order of first appearance; None empty; ``digits`` digits)."""
    columns = list(dict.fromkeys(k for r in rows for k in r))
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns)
        w.writeheader()
        for r in rows:
            w.writerow({c: "" if r.get(c) is None else (f"{r[c]:.{digits}g}" if isinstance(r[c], float) else r[c])
                        for c in columns})
