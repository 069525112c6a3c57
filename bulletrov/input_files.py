"""Input files checked by kind and size before they are read.

Every file the user names is opened through :func:`open_input`: refused after one ``stat`` unless it
is a regular file within the size limit of its kind (the README's "Scenario files" states them), then
opened without blocking (a FIFO swapped in cannot stall it), checked again on the descriptor and read
through :func:`read_limited`, never beyond the limit. Every refusal is a one-line
:class:`~bulletrov.errors.ConfigError` naming the file.
"""

from __future__ import annotations

import errno
import os
import stat
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, BinaryIO, Iterator

from bulletrov.errors import ConfigError

if TYPE_CHECKING:
    from PIL.Image import Image

#: largest scenario, vehicle or world file [bytes] (1 MiB: parsed in about 3 s of CPU)
MAX_YAML_BYTES = 1024 * 1024
#: most pixels of a heightmap (1025 x 1025, a 2 km square at 2 m): Bullet's heightfield of it takes
#: about 1.4 GB and 7 s to build (2049 x 2049: 5.3 GB and 33 s; PyBullet crashes from about 2900 x 2900)
MAX_HEIGHTMAP_PIXELS = 1025 * 1025
#: largest heightmap file [bytes] (a .npy of MAX_HEIGHTMAP_PIXELS float64 depths is 8.4 MB)
MAX_HEIGHTMAP_BYTES = 16 * 1024 * 1024
#: most pixels of a seabed texture (4096 x 4096; decoded, 64 MiB of RGBA)
MAX_TEXTURE_PIXELS = 4096 * 4096
#: largest seabed texture file [bytes]
MAX_TEXTURE_BYTES = 64 * 1024 * 1024

_KINDS = ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a named pipe (FIFO)"), (stat.S_ISCHR, "a character device"),
          (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))


def size_text(n: int) -> str:
    """A size in the units of the limits: ``1.81 MB``, ``512 KB``, ``20 bytes`` (binary units)."""
    if n >= 1024 ** 3:
        return f"{n / 1024 ** 3:.3g} GB"
    if n >= 1024 * 1024:
        return f"{n / (1024 * 1024):.3g} MB"
    if n >= 1024:
        return f"{n / 1024:.3g} KB"
    return f"{n} bytes"


def _why(e: OSError) -> str:
    if e.errno in (errno.ENOENT, errno.ENOTDIR):
        return "file not found"
    if e.errno == errno.ELOOP:
        return "cannot read: a loop of symbolic links"
    if e.errno == errno.ENAMETOOLONG:
        return "cannot read: the file name is too long"
    if e.errno == errno.EACCES:
        return "cannot read: permission denied"
    return f"cannot read: {(e.strerror or str(e)).lower()}"


def _a(noun: str) -> str:
    return f"{'an' if noun[:1] in 'aeiou' else 'a'} {noun}"


def _check(st: os.stat_result, path: Path, max_bytes: int, what: str) -> None:
    for test, kind in _KINDS:
        if test(st.st_mode):
            raise ConfigError(f"{kind}, not {_a(what)}", path)
    if not stat.S_ISREG(st.st_mode):
        raise ConfigError(f"not a regular file, not {_a(what)}", path)
    if st.st_size > max_bytes:
        raise ConfigError(f"{size_text(st.st_size)} is larger than the limit of {size_text(max_bytes)} for {what}s",
                          path)


def check_input(path: Path, max_bytes: int, what: str = "input file") -> os.stat_result:
    """Refuse ``path`` unless it is a regular file of at most ``max_bytes``, without opening it; its ``stat``."""
    try:
        st = os.stat(path)
    except OSError as e:
        raise ConfigError(_why(e), path) from None
    _check(st, path, max_bytes, what)
    return st


@contextmanager
def open_input(path: Path, max_bytes: int, what: str = "input file") -> Iterator[BinaryIO]:
    """The checked file (see the module docstring), open for binary reading; ConfigError naming it."""
    check_input(path, max_bytes, what)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags)
    except OSError as e:
        raise ConfigError(_why(e), path) from None
    try:
        _check(os.fstat(fd), path, max_bytes, what)  # the same file as the one checked
        f = os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise
    with f:
        yield f


def read_limited(f: BinaryIO, path: Path, max_bytes: int, what: str = "input file") -> bytes:
    """All of an open input file, refused (ConfigError) as soon as it holds more than ``max_bytes``."""
    try:
        data = f.read(max_bytes + 1)
    except OSError as e:
        raise ConfigError(_why(e), path) from None
    if len(data) > max_bytes:
        raise ConfigError(f"larger than the limit of {size_text(max_bytes)} for {what}s", path)
    return data


def read_input_text(path: Path, max_bytes: int = MAX_YAML_BYTES, what: str = "input file") -> str:
    """The checked file's text (UTF-8; a byte-order mark is dropped)."""
    with open_input(path, max_bytes, what) as f:
        data = read_limited(f, path, max_bytes, what)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise ConfigError(f"cannot read: not UTF-8 text (byte 0x{data[e.start]:02x} at offset {e.start})",
                          path) from None


def check_pixels(width: int, height: int, max_pixels: int, path: Path) -> None:
    """Refuse an image or grid of more than ``max_pixels`` (a ConfigError naming the file)."""
    if width * height > max_pixels:
        side = round(max_pixels ** 0.5)
        raise ConfigError(f"{width} x {height} pixels, more than the limit of {side} x {side}", path)


def open_image(f: BinaryIO, path: Path, max_pixels: int, what: str = "image") -> "Image":
    """The image of an open input file, its size checked, not yet decoded (decode it under :func:`quiet_pillow`)."""
    from PIL import Image as pil, UnidentifiedImageError

    with quiet_pillow():
        try:
            im = pil.open(f)
        except pil.DecompressionBombError:
            side = round(max_pixels ** 0.5)
            raise ConfigError(f"more pixels than the limit of {side} x {side}", path) from None
        except UnidentifiedImageError:
            raise ConfigError(f"cannot read: not an image file (expected {_a(what)} as PNG)", path) from None
        except (OSError, ValueError, SyntaxError) as e:
            raise ConfigError(f"cannot read {_a(what)}: {str(e).splitlines()[0] if str(e) else type(e).__name__}",
                              path) from None
    check_pixels(im.size[0], im.size[1], max_pixels, path)
    return im


@contextmanager
def quiet_pillow() -> Iterator[None]:
    """Pillow's warnings silenced: the limits here are checked with the project's own messages."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield
