"""Preloaded by the worker processes of the embedded cluster: a terminal's Ctrl-C reaches the whole
process group, and only the client should answer it (a worker would die printing a traceback).
Importing this module imports what a run needs, so that workers forked from the client start with it.
"""

from __future__ import annotations

import signal
import threading
from typing import Any

import bulletrov.config.loading  # noqa: F401
import bulletrov.recording.outputs  # noqa: F401
import bulletrov.simulation  # noqa: F401


def dask_setup(worker: Any) -> None:
    """Dask's preload hook: ignore SIGINT in this worker process."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
