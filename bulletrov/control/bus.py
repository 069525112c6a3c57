"""In-process publish/subscribe on named topics: the latest value and its timestamp per topic."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable


@dataclass(frozen=True)
class Message:
    """A value on a topic and the simulated time [s] it was published."""

    value: Any
    t: float
    publisher: str


class Bus:
    """Latest message per topic; records who publishes and who reads what (for ``bulletrov graph``)."""

    def __init__(self) -> None:
        self._latest: dict[str, Message] = {}
        self.publishers: dict[str, set[str]] = {}
        self.readers: dict[str, set[str]] = {}
        #: called with (topic, value, t, publisher) on every publish (e.g. a topic recorder)
        self.listener: Callable[[str, Any, float, str], None] | None = None

    def publish(self, topic: str, value: Any, t: float, publisher: str = "") -> None:
        self._latest[topic] = Message(value, t, publisher)
        self.publishers.setdefault(topic, set()).add(publisher)
        if self.listener is not None:
            self.listener(topic, value, t, publisher)

    def latest(self, topic: str, reader: str = "") -> Message | None:
        """The newest message on ``topic`` (None before the first)."""
        if reader:
            self.readers.setdefault(topic, set()).add(reader)
        return self._latest.get(topic)

    def value(self, topic: str, reader: str = "") -> Any:
        m = self.latest(topic, reader)
        return None if m is None else m.value

    @property
    def topics(self) -> list[str]:
        return sorted(self._latest)
