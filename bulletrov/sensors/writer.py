"""A background writer for the image files sensors produce (PNG, MP4 frames, .npy): encoding runs on
one helper thread, in the order the jobs were given, while the simulation renders the next frame
(OpenCV and zlib release the GIL). At most ``depth`` jobs wait; an error in a job is raised by the
next :meth:`FileWriter.submit` or by :meth:`FileWriter.close`."""

from __future__ import annotations

import queue
import threading
from typing import Callable

#: jobs waiting at most (frames held in memory)
DEPTH = 4


class FileWriter:
    def __init__(self, depth: int = DEPTH) -> None:
        self._jobs: queue.Queue[Callable[[], None] | None] = queue.Queue(maxsize=depth)
        self._error: BaseException | None = None
        self._thread: threading.Thread | None = None

    def submit(self, job: Callable[[], None]) -> None:
        """Run ``job`` on the helper thread after the jobs before it (blocks while ``depth`` wait)."""
        self._raise()
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="bulletrov-files", daemon=True)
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
