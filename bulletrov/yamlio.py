"""Reading YAML input safely: scenario, vehicle and world files, ``--set`` and ``--vary`` values.

Every input file goes through :func:`read_mapping` and every command-line value through :func:`loads`
(libyaml's C loader where PyYAML has it). Compared with ``yaml.safe_load``: scientific notation is a
float (``5e-4``, as YAML 1.2); a key given twice is an error naming its line; an empty file or a
document that is not a mapping is an error; a file is refused by kind and size before it is opened
(:mod:`bulletrov.input_files`); aliases expanding to more than :data:`ALIAS_BUDGET` extra nodes,
recursive aliases and nesting deeper than :data:`MAX_DEPTH` are refused on the composed node graph,
before any Python value is built. Every failure is a one-line :class:`~bulletrov.errors.ConfigError`.

A text is parsed once per process: :func:`read_mapping` keeps the documents (or errors) of the last
few texts it parsed, by the text, so the kernel choice of :mod:`bulletrov.run_size` and the loader parse
a scenario once, and a sweep's checks parse the vehicle and world files once.
"""

from __future__ import annotations

import re
from collections import OrderedDict
from pathlib import Path
from typing import Any

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode

from bulletrov.errors import ConfigError, excerpt
from bulletrov.input_files import MAX_YAML_BYTES, read_input_text, size_text

#: input files (and command-line values) larger than this are refused before parsing [bytes]
MAX_FILE_BYTES = MAX_YAML_BYTES
#: nodes that aliases may add to a document beyond those written out in it
ALIAS_BUDGET = 10_000
#: deepest nesting of mappings and lists accepted
MAX_DEPTH = 64

_MERGE_TAG = "tag:yaml.org,2002:merge"
_FLOAT_TAG = "tag:yaml.org,2002:float"

# YAML 1.2 core-schema floats, plus YAML 1.1's underscores, base 60 and .inf/.nan spellings (as PyYAML's)
_FLOAT = re.compile(r"""^(?:
     [-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
    |[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?
    |[-+]?[0-9][0-9_]*(?::[0-5]?[0-9])+\.[0-9_]*
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""", re.X)

_Base: type = yaml.CSafeLoader if getattr(yaml, "__with_libyaml__", False) else yaml.SafeLoader


class Loader(_Base):  # type: ignore[misc, valid-type]
    """A safe loader (libyaml's when present) that reads YAML 1.2 floats."""


Loader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if tag != _FLOAT_TAG]
    for first, resolvers in _Base.yaml_implicit_resolvers.items()
}
Loader.add_implicit_resolver(_FLOAT_TAG, _FLOAT, list("-+0123456789."))


def _line(node: Node) -> str:
    return f"line {node.start_mark.line + 1}" if node.start_mark is not None else "somewhere"


def _check_graph(root: Node) -> None:
    """Refuse duplicate keys, recursive aliases, deep nesting and alias expansion beyond the budget:
    the size and depth with every alias expanded, counted without expanding (each collection once)."""
    size: dict[int, int] = {}    # id(collection) -> nodes in its subtree, aliases expanded
    height: dict[int, int] = {}  # id(collection) -> levels of its subtree, aliases expanded
    on_path: set[int] = set()    # the collection being walked and its ancestors
    written = 0                  # nodes as written out
    stack: list[tuple[Node, list[Node] | None]] = [(root, None)]
    while stack:
        node, kids = stack.pop()
        key = id(node)
        if kids is not None:  # second visit: the children are done
            on_path.discard(key)
            n, h = 1, 1
            for k in kids:
                if isinstance(k, ScalarNode):
                    n += 1
                else:
                    n += size[id(k)]
                    h = max(h, height[id(k)] + 1)
            size[key], height[key] = n, h
            continue
        if key in size:
            continue
        if isinstance(node, ScalarNode):
            size[key], height[key] = 1, 1
            written += 1
            continue
        if key in on_path:
            raise ConfigError(f"{_line(node)}: recursive alias (a node that contains itself)")
        if isinstance(node, MappingNode):
            _check_duplicates(node)
            kids = [k for pair in node.value for k in pair]
        else:
            kids = list(node.value)
        written += 1 + sum(1 for k in kids if isinstance(k, ScalarNode))
        on_path.add(key)
        stack.append((node, kids))
        stack.extend((k, None) for k in kids if not isinstance(k, ScalarNode) and id(k) not in size)
    if size[id(root)] - written > ALIAS_BUDGET:
        raise ConfigError(f"aliases expand the document by more than the alias budget of {ALIAS_BUDGET} "
                          f"nodes (an alias bomb?)")
    if height[id(root)] > MAX_DEPTH:
        raise ConfigError(f"nested deeper than {MAX_DEPTH} levels")


def _check_duplicates(node: MappingNode) -> None:
    seen: set[tuple[str, str]] = set()
    for key_node, _ in node.value:
        if not isinstance(key_node, ScalarNode) or key_node.tag == _MERGE_TAG:
            continue
        k = (key_node.tag, key_node.value)
        if k in seen:
            raise ConfigError(f"{_line(key_node)}: duplicate key {excerpt(key_node.value)}")
        seen.add(k)


def _load(text: str) -> Any:
    """Parse one YAML document; ConfigError (without file or key) on any problem."""
    if len(text) > MAX_FILE_BYTES:
        raise ConfigError(f"larger than the limit of {size_text(MAX_FILE_BYTES)}")
    loader = Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _check_graph(node)
        return loader.construct_document(node)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
        problem = getattr(e, "problem", None) or str(e)
        raise ConfigError(f"YAML syntax error: {where}{excerpt(problem, quote=False)}") from None
    except RecursionError:
        raise ConfigError(f"nested deeper than {MAX_DEPTH} levels") from None
    finally:
        loader.dispose()


#: texts whose documents are kept (see the module docstring), and their total size [characters]
KEPT_FILES, KEPT_CHARS = 32, 4 * MAX_FILE_BYTES
_kept: OrderedDict[str, dict[str, Any] | ConfigError] = OrderedDict()


def read_mapping(path: Path, what: str = "input file") -> dict[str, Any]:
    """Read a YAML file of one mapping (``what`` names the kind in its ConfigErrors); the mapping is shared
    with later reads of the same text: do not change it."""
    text = read_input_text(path, MAX_FILE_BYTES, what)
    doc = _kept.get(text)
    if doc is not None:
        _kept.move_to_end(text)
    else:
        try:
            doc = _parse(text, path)
        except ConfigError as e:
            doc = e
        _kept[text] = doc
        while len(_kept) > KEPT_FILES or sum(len(t) for t in _kept) > KEPT_CHARS:
            _kept.popitem(last=False)
    if isinstance(doc, ConfigError):
        raise ConfigError(doc.message, path, doc.key)
    return doc


def _parse(text: str, path: Path) -> dict[str, Any]:
    try:
        data = _load(text)
    except ConfigError as e:
        raise ConfigError(e.message, path) from None
    if data is None:
        raise ConfigError("the file is empty (expected a mapping of keys)", path)
    if not isinstance(data, dict):
        raise ConfigError(f"expected a mapping of keys at the top level, got {_kind(data)}", path)
    return data


def loads(text: str, source: str | Path = "command line", key: str | None = None) -> Any:
    """Parse one YAML value given on the command line (``--set KEY=VALUE``, ``--vary KEY=[...]``)."""
    try:
        return _load(text)
    except ConfigError as e:
        raise ConfigError(e.message, source, key) from None


def _kind(value: Any) -> str:
    return {list: "a list", str: "a string", int: "a number", float: "a number", bool: "a boolean"}.get(
        type(value), type(value).__name__)
