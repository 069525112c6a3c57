"""Locations of the data shipped with the package (urdf, vehicles, worlds, scenarios).

A wheel installs them as ``bulletrov/data/<kind>/`` beside the code; an editable install or a source
checkout has them at the top of the repository, next to the ``bulletrov/`` folder.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

_KINDS = ("urdf", "vehicles", "worlds", "scenarios")
_PACKAGE = Path(__file__).resolve().parent


def _from_import_system(kind: str) -> Path | None:
    """The folder the import system knows for ``bulletrov.data.<kind>`` (its ``MultiplexedPath``'s first)."""
    try:
        root = resources.files(f"bulletrov.data.{kind}")
    except (ModuleNotFoundError, ValueError, TypeError):
        return None
    for c in getattr(root, "_paths", None) or [root]:
        try:
            p = Path(c)
        except TypeError:  # not on the file system (a zip import)
            continue
        if p.is_dir():
            return p
    return None


def data_dir(kind: str) -> Path:
    """Folder of shipped files of one kind (``urdf``, ``vehicles``, ``worlds`` or ``scenarios``)."""
    if kind not in _KINDS:
        raise ValueError(f"unknown data kind {kind!r}")
    for candidate in (_PACKAGE / "data" / kind, _PACKAGE.parent / kind):
        if candidate.is_dir():
            return candidate
    found = _from_import_system(kind)
    # The folder of an installed wheel, even if missing, names the problem best in "not found" errors.
    return found if found is not None else _PACKAGE / "data" / kind


def shipped_names(kind: str) -> list[str]:
    """Names (file stems) of the shipped YAML files of one kind."""
    return sorted(p.stem for p in data_dir(kind).glob("*.yaml"))


def scenario_file(ref: str | Path) -> Path:
    """The file of a scenario argument: a path (checked when read), or a shipped scenario's name (``demo``;
    a bare name that is a file here is that file; neither: a ConfigError listing the shipped ones)."""
    import os

    from bulletrov.errors import ConfigError

    p = Path(ref)
    if p.is_file() or p.suffix or "/" in str(ref):
        return p
    shipped = data_dir("scenarios") / f"{ref}.yaml"
    if shipped.is_file():  # a bare name: the shipped scenario, even beside a folder of that name (--out demo)
        return shipped
    if os.path.lexists(p):
        return p
    raise ConfigError(f"no such file, nor a shipped scenario (shipped: {', '.join(shipped_names('scenarios'))})",
                      str(ref))
