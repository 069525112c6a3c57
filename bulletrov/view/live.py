"""The live view as one more observer of a run: each vehicle's samples, camera frames and contacts go
to the :class:`~bulletrov.view.server.Viewer`, which redraws on its own thread at most
:data:`~bulletrov.view.server.MAX_UPDATES_PER_S` times a second of wall time, whatever the run's speed.

The observer only reads what the run hands it (it changes nothing, so a run writes the same bytes with
and without the view) and copies little: the samples at most every :data:`SAMPLE_PERIOD_S` of simulated
time, the newest camera frames.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from bulletrov import state
from bulletrov.observer import Observer, Rows, RunEnd
from bulletrov.view.server import Samples, VehicleSpec, Viewer

if TYPE_CHECKING:
    from bulletrov.observer import VehicleView
    from bulletrov.sensors.base import Sensor

#: the view keeps a vehicle's sample at most this often [s of simulated time]
SAMPLE_PERIOD_S = 0.02


class LiveObserver(Observer):
    """Feeds one vehicle of a running simulation to a live :class:`Viewer`."""

    def __init__(self, viewer: Viewer, spec: VehicleSpec) -> None:
        self.viewer = viewer
        self.spec = spec
        self._stride = 1
        self._rpm = slice(0, 0)
        self._stores = {fs.name: fs for fs in spec.frames}

    def on_start(self, sim: "VehicleView") -> None:
        self._stride = max(int(sim.stride), int(round(SAMPLE_PERIOD_S / sim.dt)) or 1)
        self._rpm = sim.layout.rpm
        self.spec.samples = Samples(sim.layout.n_thrusters)
        self._unsubscribe = []
        for sensor in sim.sensors:
            fs = self._stores.get(sensor.name)
            if fs is not None and fs.kind == "sonar" and hasattr(sensor, "fan_image"):
                self._unsubscribe.append(sim.bus.subscribe(f"sensors/{sensor.name}", self._sonar(fs, sensor)))

    @staticmethod
    def _sonar(fs: Any, sensor: Any) -> Any:
        def on_message(msg: Any) -> None:
            t, fields, _ = msg.value
            intensity = np.array(fields["intensity"], copy=True)
            fs.add(float(t), lambda: sensor.fan_image(intensity))  # drawn only when shown

        return on_message

    def on_rows(self, sim: "VehicleView", rows: Rows) -> None:
        steps, data = rows.every(self._stride)
        if len(steps):
            self.spec.samples.append(steps * rows.dt, data[:, state.P], data[:, state.Q], data[:, state.NU],
                                     data[:, self._rpm])
            self.viewer.notify()

    def on_frame(self, sim: "VehicleView", sensor: "Sensor", frame: tuple[float, np.ndarray, np.ndarray]) -> None:
        fs = self._stores.get(getattr(sensor, "name", ""))
        if fs is not None:
            fs.add(float(frame[0]), np.array(frame[1][..., :3], dtype=np.uint8))

    def on_contacts(self, sim: "VehicleView", contacts: list[tuple[float, str, float, float, float, float]]) -> None:
        for t, _, n, e, d, _f in contacts:
            self.spec.contacts_t.append(float(t))
            self.spec.contacts_ned.append([float(n), float(e), float(d)])

    def on_end(self, sim: "VehicleView", end: RunEnd) -> None:
        for unsubscribe in getattr(self, "_unsubscribe", []):
            unsubscribe()
        self._unsubscribe = []
        self.viewer.finish()


def observers_by_name(observers: dict[str, Any]) -> dict[str, list[Observer]]:
    """{vehicle: [its live observer]} to add to a run's ``vehicle_observers``."""
    return {name: [obs] for name, obs in observers.items()}
