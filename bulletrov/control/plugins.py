"""Load user module classes named in a scenario: ``my_ctrl.py:MyController`` or ``package.module:Class``."""

from __future__ import annotations

import importlib
import importlib.util
import sys
from pathlib import Path

from bulletrov.control.module import Module
from bulletrov.errors import ConfigError


def load_plugin(spec: str, base_dir: Path | None, file: str, key: str, base: type = Module) -> type:
    """The subclass of ``base`` (a control Module by default) named by ``spec``; a ConfigError (one
    line) for every way it can fail."""
    if ":" not in spec:
        raise ConfigError(f"expected FILE.py:Class or package.module:Class, got {spec!r}", file, key)
    where, cls_name = spec.rsplit(":", 1)
    try:
        if where.endswith(".py"):
            path = Path(where).expanduser()
            path = path if path.is_absolute() or base_dir is None else (base_dir / path)
            if not path.is_file():
                raise ConfigError(f"plug-in file not found: {path}", file, key)
            mod_name = f"bulletrov_plugin_{abs(hash(str(path.resolve())))}"
            loader_spec = importlib.util.spec_from_file_location(mod_name, path)
            assert loader_spec is not None and loader_spec.loader is not None
            module = importlib.util.module_from_spec(loader_spec)
            sys.modules[mod_name] = module
            loader_spec.loader.exec_module(module)
        else:
            module = importlib.import_module(where)
    except ConfigError:
        raise
    except Exception as e:  # the user's code failed to import: say so in one line
        raise ConfigError(f"cannot import plug-in {spec!r}: {type(e).__name__}: {e}", file, key) from None
    cls = getattr(module, cls_name, None)
    if cls is None:
        raise ConfigError(f"plug-in {spec!r}: no class {cls_name!r} in {where}", file, key)
    if not (isinstance(cls, type) and issubclass(cls, base)):
        raise ConfigError(f"plug-in {spec!r} is not a subclass of {base.__module__}.{base.__name__}", file, key)
    return cls
