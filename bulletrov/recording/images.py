"""The image files of a run's cameras and sonars, written by an observer while the run goes (one part of
:class:`~bulletrov.recording.outputs.RunFolder`; the sensors only take the images).

Per camera (``type: camera`` or ``depth_camera``), in ``DIR/camera/``: ``NAME_000123.png`` (RGB),
``NAME_depth_000123.png`` (range in mm, 16-bit, 65535 where nothing is within range) with
``depth_image``, ``NAME_seg_000123.png`` (body id + 1, 16-bit) and ``NAME_bodies.csv`` with
``segmentation``, ``NAME.mp4`` with ``video``, and ``NAME.csv`` (t, frame, file). Per sonar, in
``DIR/sensors/sonar/``: ``NAME_000123.npy`` (float32 intensity), ``NAME_000123.png`` (the fan, with its
outline, range rings and dB scale: :mod:`~bulletrov.recording.sonar_fan`) and
``NAME.csv`` (t, frame, png, npy).

Cameras hand their frames to :meth:`ImageFiles.on_frame`; a sonar's pings are read from its bus topic
``sensors/NAME`` (``(t, {"intensity", "range", "bearing"}, True)``), subscribed at the start of each
run. Encoding (PNG, MP4, .npy) runs on one :class:`ImageWriter` thread per sensor, in the order the
images were taken, at most :data:`DEPTH` images waiting (the loop waits when the disk is slower than
the sensor), as the CSV writer of :mod:`bulletrov.recording.timeseries` writes its blocks. The index
line of an image is written (and flushed) after its files, so a run that dies keeps every image it
wrote and an index of exactly those; the end of a run (also an error or Ctrl-C) drains the queue.
"""

from __future__ import annotations

import queue
import threading
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

import numpy as np

from bulletrov.observer import Observer, RunEnd

if TYPE_CHECKING:
    from bulletrov.control.bus import Message
    from bulletrov.sensors.base import Sensor
    from bulletrov.sensors.camera import CameraSensor
    from bulletrov.observer import VehicleView

#: images waiting at most per sensor (held in memory)
DEPTH = 4


class ImageWriter:
    """Jobs run on one helper thread in the order given (OpenCV, zlib and NumPy's file writing release
    the GIL), at most ``depth`` waiting; an error in a job is raised by the next :meth:`submit` or by
    :meth:`close` (the jobs after it are dropped)."""

    def __init__(self, depth: int = DEPTH) -> None:
        self._jobs: queue.Queue[Callable[[], None] | None] = queue.Queue(maxsize=depth)
        self._error: BaseException | None = None
        self._thread: threading.Thread | None = None

    def submit(self, job: Callable[[], None]) -> None:
        """Run ``job`` on the helper thread after the jobs before it (blocks while ``depth`` wait)."""
        self._raise()
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="bulletrov-images", daemon=True)
            self._thread.start()
        self._jobs.put(job)

    def _run(self) -> None:
        while True:
            job = self._jobs.get()
            if job is None:
                return
            if self._error is None:
                try:
                    job()
                except BaseException as e:  # kept for the simulation's thread
                    self._error = e

    def _raise(self) -> None:
        if self._error is not None:
            err, self._error = self._error, None
            raise err

    def close(self) -> None:
        """Wait for every job given; raise the first error of one."""
        if self._thread is not None:
            self._jobs.put(None)
            self._thread.join()
            self._thread = None
        self._raise()


class _Index:
    """A CSV index under its header, one line per image, flushed line by line (on the writer's thread)."""

    def __init__(self, path: Path, header: str) -> None:
        self._f = open(path, "w")
        self._f.write(header + "\n")
        self._f.flush()

    def add(self, line: str) -> None:
        self._f.write(line + "\n")
        self._f.flush()

    def close(self) -> None:
        self._f.close()


class _SensorFiles:
    """The files of one imaging sensor in ``folder``: its writer thread and its index (``NAME.csv``)."""

    index_header = ""

    def __init__(self, sensor: Any, folder: Path) -> None:
        self.sensor = sensor
        self.cfg: Any = sensor.cfg
        self.name = sensor.name
        self.folder = folder
        self.frames = 0
        self.writer = ImageWriter()
        folder.mkdir(parents=True, exist_ok=True)
        self._index = _Index(folder / f"{self.name}.csv", self.index_header)


class CameraFiles(_SensorFiles):
    """The files of one camera (see the module docstring)."""

    index_header = "t,frame,file"

    def __init__(self, sensor: "CameraSensor", folder: Path) -> None:
        super().__init__(sensor, folder)
        self._video: Any = None

    def add(self, t: float, rgb: np.ndarray, rng: np.ndarray, seg: np.ndarray | None) -> None:
        frame, self.frames = self.frames, self.frames + 1
        seg = seg.copy() if seg is not None and self.cfg.segmentation else None
        self.writer.submit(lambda: self._write(t, frame, rgb, rng, seg))

    def _write(self, t: float, frame: int, rgb: np.ndarray, rng: np.ndarray, seg: np.ndarray | None) -> None:
        import cv2

        cfg, folder, name = self.cfg, self.folder, self.name
        bgr = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)  # OpenCV's order; a copy without the GIL, unlike NumPy's
        png = f"{name}_{frame:06d}.png"
        if cfg.png:
            cv2.imwrite(str(folder / png), bgr)
        if cfg.depth_image:
            mm = np.clip(np.where(np.isfinite(rng), rng * 1000.0, 65535), 0, 65535).astype(np.uint16)
            cv2.imwrite(str(folder / f"{name}_depth_{frame:06d}.png"), mm)
        if seg is not None:
            cv2.imwrite(str(folder / f"{name}_seg_{frame:06d}.png"), np.clip(seg + 1, 0, 65535).astype(np.uint16))
        if cfg.video:
            if self._video is None:
                self._video = cv2.VideoWriter(str(folder / f"{name}.mp4"), cv2.VideoWriter_fourcc(*"mp4v"),
                                              float(cfg.rate), (cfg.width, cfg.height))
            self._video.write(bgr)
        self._index.add(f"{t:.10g},{frame},{png if cfg.png else ''}")

    def close(self) -> None:
        try:
            self.writer.close()
        finally:
            if self._video is not None:
                self._video.release()
                self._video = None
            self._index.close()
            if self.cfg.segmentation:
                with open(self.folder / f"{self.name}_bodies.csv", "w") as f:
                    f.write("id,value,name\n")
                    for body, name in sorted(self.sensor.body_names().items()):
                        f.write(f"{body},{body + 1},{name}\n")


class SonarFiles(_SensorFiles):
    """The files of one sonar (see the module docstring)."""

    index_header = "t,frame,png,npy"

    def __init__(self, sensor: Any, folder: Path) -> None:
        super().__init__(sensor, folder)
        self._overlay: Any = None  #: the fan's outline, rings and scale (sonar_fan.FanOverlay), drawn once

    def on_message(self, msg: "Message") -> None:
        t, fields, _ = msg.value
        frame, self.frames = self.frames, self.frames + 1
        self.writer.submit(lambda: self._write(float(t), frame, fields["intensity"]))

    def _write(self, t: float, frame: int, intensity: np.ndarray) -> None:
        png = f"{self.name}_{frame:06d}.png" if self.cfg.png else ""
        npy = f"{self.name}_{frame:06d}.npy" if self.cfg.npy else ""
        if png:
            import cv2

            fan = self.sensor.fan_image(intensity)
            if self._overlay is None:
                from bulletrov.recording.sonar_fan import FanOverlay

                s = self.sensor
                self._overlay = FanOverlay(fan.shape[0], fan.shape[1], s.r_min, s.r_max, s.fov_h,
                                           float(self.cfg.dynamic_range_db))
            cv2.imwrite(str(self.folder / png), self._overlay.apply(fan))
        if npy:
            np.save(self.folder / npy, intensity)
        self._index.add(f"{t:.10g},{frame},{png},{npy}")

    def close(self) -> None:
        try:
            self.writer.close()
        finally:
            self._index.close()


class ImageFiles(Observer):
    """The image files of every camera and sonar of a run in the run folder ``out`` (see the module
    docstring); nothing for the other sensors."""

    def __init__(self, out: Path) -> None:
        self.out = Path(out)
        self._cameras: dict[str, CameraFiles] = {}
        self._sonars: dict[str, SonarFiles] = {}
        self._unsubscribe: list[Callable[[], None]] = []
        self.frames: dict[str, int] = {}  #: images written per sensor, at the end of a run

    def on_start(self, sim: "VehicleView") -> None:
        from bulletrov.sensors.camera import CameraSensor
        from bulletrov.sensors.sonar import SonarSensor

        self._cameras, self._sonars = {}, {}
        for s in sim.sensors:
            if isinstance(s, CameraSensor):
                self._cameras[s.name] = CameraFiles(s, self.out / s.files_folder)
            elif isinstance(s, SonarSensor):
                files = self._sonars[s.name] = SonarFiles(s, self.out / s.files_folder)
                self._unsubscribe.append(sim.bus.subscribe(f"sensors/{s.name}", files.on_message))

    def on_frame(self, sim: "VehicleView", sensor: "Sensor", frame: tuple[float, np.ndarray, np.ndarray]) -> None:
        files = self._cameras.get(sensor.name)
        if files is not None:
            t, rgb, rng = frame
            files.add(t, rgb, rng, getattr(sensor, "last_segmentation", None))

    def on_end(self, sim: "VehicleView", end: RunEnd) -> None:
        for unsubscribe in self._unsubscribe:
            unsubscribe()
        self._unsubscribe = []
        failed: list[BaseException] = []
        for files in [*self._cameras.values(), *self._sonars.values()]:  # every sensor's files end
            try:
                files.close()
            except Exception as e:  # noqa: BLE001 - raised below
                failed.append(e)
        self.frames = {name: f.frames for name, f in [*self._cameras.items(), *self._sonars.items()]}
        if failed:
            raise failed[0]
