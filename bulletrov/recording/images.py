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
run. Encoding (PNG, MP4, .npy) runs on :class:`ImageWriter` threads, at most :data:`DEPTH` images
waiting per sensor (the loop waits when the disk is slower than the sensor), as the CSV writer of
:mod:`bulletrov.recording.timeseries` writes its blocks: a camera's PNGs on :data:`WORKERS` threads
side by side (the same bytes: each file is one encoder's), its video frames and index lines in the
order the frames were taken; a sonar's files on one thread, in order. The index line of an image is
written (and flushed) after its files, so a run that dies keeps every image it wrote and an index of
exactly those; the end of a run (also an error or Ctrl-C) drains the queue.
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
#: writer threads of a camera: a frame's PNG can take as long to encode as the next frame to render
WORKERS = 2


class _Failed:
    """The exception a job raised, kept for its turn to be committed."""

    def __init__(self, error: BaseException) -> None:
        self.error = error


class ImageWriter:
    """Jobs run on ``workers`` helper threads (OpenCV, zlib and NumPy's file writing release the GIL), at
    most ``depth`` waiting; each job's ``commit`` (given its result) runs after the commits of the jobs
    before it, one at a time, so that what must be in order (an index line, a video frame) is. With
    one worker the jobs themselves run in order. An error in a job or a commit is raised by the next
    :meth:`submit` or by :meth:`close`; the commits after it are dropped (the jobs before it are
    committed)."""

    def __init__(self, depth: int = DEPTH, workers: int = 1) -> None:
        self._jobs: queue.Queue[tuple[int, Callable[[], Any], Callable[[Any], None] | None] | None] = \
            queue.Queue(maxsize=depth)
        self._workers = max(1, int(workers))
        self._error: BaseException | None = None
        self._threads: list[threading.Thread] = []
        self._submitted = 0  #: jobs given so far
        self._turn = 0  #: the job whose commit is next
        self._order = threading.Condition()

    def submit(self, job: Callable[[], Any], commit: Callable[[Any], None] | None = None) -> None:
        """Run ``job`` on a helper thread and then ``commit(its result)`` after the commits before it
        (blocks while ``depth`` wait)."""
        self._raise()
        if not self._threads:
            self._threads = [threading.Thread(target=self._run, name="bulletrov-images", daemon=True)
                             for _ in range(self._workers)]
            for t in self._threads:
                t.start()
        self._jobs.put((self._submitted, job, commit))
        self._submitted += 1

    def _run(self) -> None:
        while True:
            item = self._jobs.get()
            if item is None:
                return
            seq, job, commit = item
            result: Any = None
            if self._error is None:
                try:
                    result = job()
                except BaseException as e:  # kept for its turn: the jobs before it are committed
                    result = _Failed(e)
            with self._order:
                while self._turn != seq:
                    self._order.wait()
                try:
                    if self._error is None:
                        if isinstance(result, _Failed):
                            self._error = result.error
                        elif commit is not None:
                            commit(result)
                except BaseException as e:  # kept for the simulation's thread
                    self._error = e
                finally:
                    self._turn += 1
                    self._order.notify_all()

    def _raise(self) -> None:
        if self._error is not None:
            err, self._error = self._error, None
            raise err

    def close(self) -> None:
        """Wait for every job given; raise the first error of one."""
        if self._threads:
            for _ in self._threads:
                self._jobs.put(None)
            for t in self._threads:
                t.join()
            self._threads = []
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

    workers = 1  #: writer threads

    def __init__(self, sensor: Any, folder: Path) -> None:
        self.sensor = sensor
        self.cfg: Any = sensor.cfg
        self.name = sensor.name
        self.folder = folder
        self.frames = 0
        self.writer = ImageWriter(workers=self.workers)
        folder.mkdir(parents=True, exist_ok=True)
        self._index = _Index(folder / f"{self.name}.csv", self.index_header)


class CameraFiles(_SensorFiles):
    """The files of one camera (see the module docstring)."""

    index_header = "t,frame,file"
    workers = WORKERS  # the frames' files encoded side by side, the video and the index in order

    def __init__(self, sensor: "CameraSensor", folder: Path) -> None:
        super().__init__(sensor, folder)
        self._video: Any = None

    def add(self, t: float, rgb: np.ndarray, rng: np.ndarray, seg: np.ndarray | None) -> None:
        frame, self.frames = self.frames, self.frames + 1
        seg = seg.copy() if seg is not None and self.cfg.segmentation else None
        self.writer.submit(lambda: self._encode(frame, rgb, rng, seg), lambda bgr: self._commit(t, frame, bgr))

    def _encode(self, frame: int, rgb: np.ndarray, rng: np.ndarray, seg: np.ndarray | None) -> np.ndarray | None:
        """The image files of one frame (on any writer thread); the BGR image for the video."""
        import cv2

        cfg, folder, name = self.cfg, self.folder, self.name
        bgr = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR) if cfg.png or cfg.video else None  # OpenCV's order; a copy
        if cfg.png:  # without the GIL, unlike NumPy's
            cv2.imwrite(str(folder / f"{name}_{frame:06d}.png"), bgr)
        if cfg.depth_image:
            mm = np.clip(np.where(np.isfinite(rng), rng * 1000.0, 65535), 0, 65535).astype(np.uint16)
            cv2.imwrite(str(folder / f"{name}_depth_{frame:06d}.png"), mm)
        if seg is not None:
            cv2.imwrite(str(folder / f"{name}_seg_{frame:06d}.png"), np.clip(seg + 1, 0, 65535).astype(np.uint16))
        return bgr

    def _commit(self, t: float, frame: int, bgr: np.ndarray | None) -> None:
        """The video frame and the index line of one frame, in the order of the frames."""
        cfg = self.cfg
        if cfg.video:
            import cv2

            if self._video is None:
                self._video = cv2.VideoWriter(str(self.folder / f"{self.name}.mp4"), cv2.VideoWriter_fourcc(*"mp4v"),
                                              float(cfg.rate), (cfg.width, cfg.height))
            self._video.write(bgr)
        self._index.add(f"{t:.10g},{frame},{f'{self.name}_{frame:06d}.png' if cfg.png else ''}")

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
