"""A script's hold on simulated time (``bulletrov sitl --control PORT``): repeatable MAVLink scripts.

In lockstep SITL waits for each reply; while the bridge holds one back, ArduSub stands still at a known
simulated time. A script (pymavlink, MAVProxy, anything with a UDP socket) sends ``until T`` to the
control port; the bridge answers SITL's frames until the reply it is about to send has a timestamp of
T s or more, holds that reply and answers the script ``held T_REPLY FRAMES`` (the reply's timestamp
and the frames stepped so far). The script then sends its MAVLink messages, waits until ArduSub's
kernel has taken them (TCP: nothing left unacknowledged, ``TIOCOUTQ`` 0), and sends the next
``until``. ArduSub reads its serial ports at fixed points of its own simulated clock (the SITL
scheduler's I/O ticks, every 10 ms), so a message delivered during a hold is read at the same simulated
time in every run: a script keyed to simulated time is repeatable (with ArduSub's file log off,
``LOG_BACKEND_TYPE 0``: its thread runs on the wall clock, docs/ardusub.md). ``until inf`` lets the run go free.

The bridge holds at its first reply until the first ``until`` comes. While it holds, SITL's re-sent
servo packets (it re-sends once a second without a reply) are counted as repeats and not answered:
SITL gets exactly one reply per frame. Anything else on the control port is answered with an
``error ...`` line and ignored.
"""

from __future__ import annotations

import math
import selectors
import socket
from typing import Any, Callable, Sequence

UNTIL = b"until"


class TimeControl:
    """The control port (a bound UDP socket) and the time the run may go to."""

    def __init__(self, sock: socket.socket) -> None:
        self.sock = sock
        self.until = 0.0  #: replies with a timestamp of this or more are held [s]
        self.client: Any = None  #: where the last ``until`` came from (``held`` goes there)
        self.holds = 0  #: times the run was held

    def due(self, t: float) -> bool:
        """A reply at ``t`` [s] is held."""
        return t >= self.until

    def hold(self, t: float, frames: int, sitl: Sequence[socket.socket], on_packet: Callable[[int], None]) -> None:
        """Hold the run at reply time ``t`` until an ``until`` beyond it. ``sitl``: the sockets SITL
        sends to (``on_packet(i)`` for each datagram on socket i meanwhile: not answered)."""
        self.holds += 1
        sel = selectors.DefaultSelector()
        try:
            sel.register(self.sock, selectors.EVENT_READ, -1)
            for i, s in enumerate(sitl):
                sel.register(s, selectors.EVENT_READ, i)
            if self.client is not None:
                self._tell(t, frames)
            while True:
                for key, _ in sel.select():
                    if key.data >= 0:
                        _drain(key.fileobj, lambda: on_packet(key.data))  # type: ignore[arg-type]
                        continue
                    data, addr = self.sock.recvfrom(256)
                    until = parse_until(data)
                    if until is None:
                        self.sock.sendto(b"error: expected 'until SECONDS' (inf: run free), got %r\n"
                                         % data[:60], addr)
                        continue
                    self.client, self.until = addr, until
                    if not self.due(t):
                        return
                    self._tell(t, frames)  # (a time already reached: still held here)
        finally:
            sel.close()

    def _tell(self, t: float, frames: int) -> None:
        self.sock.sendto(b"held %.17g %d\n" % (t, frames), self.client)


def parse_until(data: bytes) -> float | None:
    """The time in ``until T`` (``inf``: no more holds); None for anything else."""
    words = data.split()
    if len(words) != 2 or words[0] != UNTIL:
        return None
    try:
        t = float(words[1])
    except ValueError:
        return None
    return t if not math.isnan(t) else None


def _drain(sock: socket.socket, each: Callable[[], None]) -> None:
    """Read every datagram waiting on ``sock`` (non-blocking), calling ``each()`` per datagram."""
    timeout = sock.gettimeout()
    sock.setblocking(False)
    try:
        while True:
            try:
                sock.recv(4096)
            except BlockingIOError:
                return
            each()
    finally:
        sock.settimeout(timeout)
