"""Checked command-line arguments: argparse ``type=`` functions and a parser whose errors are one line.

A bad argument is bad input: exit code 2 and one line on stderr (``bulletrov: command line: --steps:
expected a positive integer, got '-5'``), no usage text and no traceback.
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path
from typing import Callable, NoReturn

from bulletrov.cli_common import EXIT_BAD_INPUT
from bulletrov.errors import excerpt


class ArgumentParser(argparse.ArgumentParser):
    """An ArgumentParser (and sub-command parser) reporting a bad command line in one line, exit code 2."""

    def error(self, message: str) -> NoReturn:
        # argparse says "argument --steps: ..." (or "argument -o/--out: ..."); name the option alone.
        m = re.match(r"argument (\S+): (.*)", message, re.S)
        text = f"{m.group(1)}: {m.group(2)}" if m else message
        sys.stderr.write(f"bulletrov: command line: {' '.join(text.split())}\n")
        self.exit(EXIT_BAD_INPUT)


def version() -> str:
    """The installed distribution's version (the package's own when run from a source tree)."""
    from importlib import metadata  # 20 ms of imports: only for --version

    try:
        return metadata.version("bulletrov")
    except metadata.PackageNotFoundError:
        from bulletrov import __version__

        return __version__


class VersionAction(argparse.Action):
    """``--version``: print ``bulletrov VERSION`` and exit (the version looked up only then)."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: object,
                 option_string: str | None = None) -> None:
        print(f"bulletrov {version()}")
        parser.exit()


def _int(text: str) -> int:
    try:
        return int(text.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {excerpt(text)}") from None


def _int_in(low: int, high: int | None, expected: str) -> Callable[[str], int]:
    """An argparse type: an integer in [low, high] (no upper bound for None)."""

    def check(text: str) -> int:
        n = _int(text)
        if n < low or (high is not None and n > high):
            raise argparse.ArgumentTypeError(f"expected {expected}, got {excerpt(text)}")
        return n

    return check


positive_int = _int_in(1, None, "a positive integer")  #: ``--steps``, ``--repeats``, ``--jobs``
nonnegative_int = _int_in(0, None, "an integer >= 0")  #: ``--design-seed``
port_number = _int_in(0, 65535, "a port number in 0..65535")  #: ``--port`` (0: the system chooses a free one)


def finite_times(text: str) -> str:
    """Comma-separated simulated times [s], each a :func:`finite_time` (``--at 5,10.5``); the text unchanged."""
    parts = [p for p in text.split(",") if p.strip()]
    if not parts:
        raise argparse.ArgumentTypeError("expected comma-separated times in seconds, got none")
    for p in parts:
        finite_time(p)
    return text


def finite_time(text: str) -> float:
    """One finite time [s] >= 0 (``control --duration``, ``--idle``)."""
    try:
        t = float(text.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a time in seconds, got {excerpt(text)}") from None
    if not math.isfinite(t) or t < 0:
        raise argparse.ArgumentTypeError(f"a time must be a finite number of seconds >= 0, got {excerpt(text)}")
    return t


def _name_max(path: Path) -> int:
    """The longest file name the file system of ``path`` (or of its nearest existing folder) allows."""
    import os

    for folder in [path, *path.parents]:
        try:
            if folder.is_dir():
                return int(os.pathconf(folder, "PC_NAME_MAX"))
        except (OSError, ValueError):
            continue
    return 255


def out_path(text: str) -> Path:
    """An output path (``--out``): not empty, each name in it no longer than its file system allows."""
    import os

    if not text.strip():
        raise argparse.ArgumentTypeError("expected a path, got an empty one")
    path = Path(text)
    limit = _name_max(path.parent if path.parent != path else path)
    for name in path.parts:
        if len(os.fsencode(name)) > limit:
            raise argparse.ArgumentTypeError(f"the name {excerpt(name, 40)} is {len(os.fsencode(name))} bytes long: "
                                             f"the file system allows at most {limit}")
    if len(os.fsencode(text)) >= 4096:
        raise argparse.ArgumentTypeError(f"the path is {len(os.fsencode(text))} bytes long: at most 4095")
    return path


def scenario_arguments(p: argparse.ArgumentParser, progress: bool = True) -> None:
    """The arguments of every command that runs a scenario into a run folder (run, ros, compare, sitl)."""
    p.add_argument("scenario", help="scenario file, or the name of a shipped scenario")
    p.add_argument("--out", type=out_path, default=None, help="output folder (default: runs/NAME)")
    set_argument(p)
    p.add_argument("--no-plots", action="store_true", help="do not write PNG plots")
    if progress:
        p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an --out folder that holds files of something other than a bulletrov run")


def set_argument(p: argparse.ArgumentParser) -> None:
    """``--set KEY=VALUE``: a scenario key overridden by dotted path with a YAML value (repeatable)."""
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario key by dotted path with a YAML value (repeatable)")
