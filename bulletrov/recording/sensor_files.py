"""``DIR/sensors/NAME.csv`` of each navigation sensor, written while the run goes (camera and sonar
images: :mod:`bulletrov.recording.images`)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from bulletrov.observer import Observer, RunEnd
from bulletrov.recording.csvstream import CsvStream

if TYPE_CHECKING:
    from bulletrov.sensors.base import Sensor
    from bulletrov.observer import VehicleView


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
