"""Locations of the data shipped inside the package (urdf, vehicles, worlds, scenarios)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

_KINDS = ("urdf", "vehicles", "worlds", "scenarios")


def data_dir(kind: str) -> Path:
    """Folder of shipped files of one kind (``urdf``, ``vehicles``, ``worlds`` or ``scenarios``)."""
    if kind not in _KINDS:
        raise ValueError(f"unknown data kind {kind!r}")
    try:
        return Path(str(resources.files(f"bulletrov.data.{kind}")))
    except ModuleNotFoundError:  # running from a source tree without installing
        return Path(__file__).resolve().parent.parent / kind


def shipped_names(kind: str) -> list[str]:
    """Names (file stems) of the shipped YAML files of one kind."""
    return sorted(p.stem for p in data_dir(kind).glob("*.yaml"))
