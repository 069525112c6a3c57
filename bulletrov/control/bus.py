"""In-process publish/subscribe on named topics: the latest value per topic, any number of subscribers,
and queues that keep every message between two reads (lossless ports)."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Any, Callable

#: a subscriber: called with every message published on its topic
Subscriber = Callable[["Message"], None]


@dataclass(frozen=True)
class Message:
    """A value on a topic: when it was published [s, simulated], by whom, and when it was taken.

    ``stamp`` is the time the value describes (a sensor sample's measurement time, which is earlier than
    ``t`` with a latency); it equals ``t`` when the publisher gives none.
    """

    topic: str
    value: Any
    t: float
    publisher: str
    stamp: float


class Queue:
    """Every message on one topic since the last :meth:`drain`, oldest first (a queued port)."""

    def __init__(self, topic: str, maxlen: int | None = None) -> None:
        self.topic = topic
        self._items: deque[Message] = deque(maxlen=maxlen)
        self.unsubscribe: Callable[[], None] = lambda: None  #: set by :meth:`Bus.queue`

    def __call__(self, msg: Message) -> None:
        self._items.append(msg)

    def __len__(self) -> int:
        return len(self._items)

    def drain(self) -> list[Message]:
        """The messages since the previous drain, oldest first; the queue is empty afterwards."""
        items = list(self._items)
        self._items.clear()
        return items


class Bus:
    """Latest message per topic, subscribers per topic (or ``"*"`` for all), and the publishers of each
    topic (for ``bulletrov graph`` and error messages)."""

    def __init__(self) -> None:
        self._latest: dict[str, Message] = {}
        self._subscribers: dict[str, list[Subscriber]] = {}
        self._everything: list[Subscriber] = []
        self.publishers: dict[str, set[str]] = {}

    def publish(self, topic: str, value: Any, t: float, publisher: str = "", stamp: float | None = None) -> None:
        """Put ``value`` on ``topic`` at simulated time ``t``; every subscriber of it hears of it now."""
        msg = Message(topic, value, t, publisher, t if stamp is None else stamp)
        self._latest[topic] = msg
        known = self.publishers.get(topic)
        if known is None:
            self.publishers[topic] = {publisher}
        elif publisher not in known:
            known.add(publisher)
        for sub in self._subscribers.get(topic, ()):
            sub(msg)
        for sub in self._everything:
            sub(msg)

    def subscribe(self, topic: str, callback: Subscriber) -> Callable[[], None]:
        """Call ``callback(message)`` for every message on ``topic`` (``"*"``: on every topic) from now on;
        returns a function that unsubscribes."""
        subs = self._everything if topic == "*" else self._subscribers.setdefault(topic, [])
        subs.append(callback)
        return lambda: subs.remove(callback) if callback in subs else None

    def queue(self, topic: str, maxlen: int | None = None) -> Queue:
        """A :class:`Queue` subscribed to ``topic`` (``maxlen``: keep only the newest that many)."""
        q = Queue(topic, maxlen)
        q.unsubscribe = self.subscribe(topic, q)
        return q

    def latest(self, topic: str) -> Message | None:
        """The newest message on ``topic`` (None before the first)."""
        return self._latest.get(topic)

    def value(self, topic: str) -> Any:
        m = self._latest.get(topic)
        return None if m is None else m.value

    @property
    def topics(self) -> list[str]:
        return sorted(self._latest)


class BusView:
    """The bus as one vehicle of several sees it (ROS-style names): a relative topic (``nav/truth``)
    is the vehicle's own (``rov1/nav/truth`` on the shared bus), an absolute one (``/rov2/nav/truth``)
    is read as it stands, so a module can follow another vehicle. Same interface as :class:`Bus`."""

    def __init__(self, bus: Bus, namespace: str) -> None:
        self.shared = bus
        self.namespace = namespace
        self._prefix = f"{namespace}/"

    def resolve(self, topic: str) -> str:
        """The topic's name on the shared bus."""
        return topic[1:] if topic.startswith("/") else self._prefix + topic

    def publish(self, topic: str, value: Any, t: float, publisher: str = "", stamp: float | None = None) -> None:
        self.shared.publish(self.resolve(topic), value, t, publisher, stamp)

    def subscribe(self, topic: str, callback: Subscriber) -> Callable[[], None]:
        """As :meth:`Bus.subscribe`; ``"*"`` is every topic of this vehicle."""
        if topic != "*":
            return self.shared.subscribe(self.resolve(topic), callback)
        prefix = self._prefix

        def own(msg: Message) -> None:
            if msg.topic.startswith(prefix):
                callback(msg)

        return self.shared.subscribe("*", own)

    def queue(self, topic: str, maxlen: int | None = None) -> Queue:
        return self.shared.queue(self.resolve(topic), maxlen)

    def latest(self, topic: str) -> Message | None:
        return self.shared.latest(self.resolve(topic))

    def value(self, topic: str) -> Any:
        return self.shared.value(self.resolve(topic))

    @property
    def publishers(self) -> dict[str, set[str]]:
        """Publishers of this vehicle's topics, by relative name."""
        n = len(self._prefix)
        return {t[n:]: who for t, who in self.shared.publishers.items() if t.startswith(self._prefix)}

    @property
    def topics(self) -> list[str]:
        """This vehicle's topics, by relative name."""
        n = len(self._prefix)
        return [t[n:] for t in self.shared.topics if t.startswith(self._prefix)]
