"""The package's layers (docs/architecture.md, "The layer rule"): each module imports only modules of its
own layer or of the layers below it, and there is no import circle. Every import counts: at the top,
inside a function, and ``if TYPE_CHECKING:`` ones (an annotation that names a module above is a part
that knows what it should not)."""

import ast
from pathlib import Path

import bulletrov

ROOT = Path(bulletrov.__file__).resolve().parent


def module_name(path: Path) -> str:
    rel = path.relative_to(ROOT.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def is_type_checking(node: ast.If) -> bool:
    t = node.test
    return (isinstance(t, ast.Name) and t.id == "TYPE_CHECKING") or (
        isinstance(t, ast.Attribute) and t.attr == "TYPE_CHECKING")


#: the layers, bottom first: (name, the modules in it). A name ending in ``.*`` is a package and all its
#: modules; a module's layer is that of its most specific entry.
LAYERS: list[tuple[str, list[str]]] = [
    ("base", ["bulletrov.errors", "bulletrov._jit", "bulletrov._pybullet", "bulletrov.arrays", "bulletrov.resources",
              "bulletrov.yamlio", "bulletrov.fields", "bulletrov.registry", "bulletrov.input_files"]),
    ("model", ["bulletrov.frames", "bulletrov.smallmat", "bulletrov.state", "bulletrov.sample", "bulletrov.hydro",
               "bulletrov.thrusters", "bulletrov.current", "bulletrov.stability", "bulletrov.urdf_geometry",
               "bulletrov.vehicle", "bulletrov.batched_physics", "bulletrov.modifiers.*", "bulletrov.control.paths", "bulletrov.control.ekf_math",
               "bulletrov.control.messages", "bulletrov.sensors.acoustics", "bulletrov.sensors.underwater",
               "bulletrov.ros.wire", "bulletrov.ros.convert", "bulletrov.ros.messages", "bulletrov.sitl.protocol",
               "bulletrov.sitl.servos"]),
    ("config", ["bulletrov.config.*", "bulletrov.sensors.config", "bulletrov.world.config", "bulletrov.world.seabed",
                "bulletrov.ros.config"]),
    ("engines", ["bulletrov.engines.*", "bulletrov.world.*", "bulletrov.render.*", "bulletrov.actuators.*",
                 "bulletrov.urdf"]),
    ("components", ["bulletrov.control.*", "bulletrov.sensors.*"]),
    ("run", ["bulletrov.observer", "bulletrov.signals", "bulletrov.inputs", "bulletrov.trace", "bulletrov.result",
             "bulletrov.vehicle_run", "bulletrov.world_run"]),
    ("recording", ["bulletrov.recording.*", "bulletrov.ros.topics", "bulletrov.ros.bag"]),
    ("facade", ["bulletrov", "bulletrov.simulation", "bulletrov.fleet", "bulletrov.runs", "bulletrov.recording.outputs",
                "bulletrov.recording.fleet_folder"]),
    ("drivers", ["bulletrov.__main__", "bulletrov.cli", "bulletrov.cli_args", "bulletrov.cli_common",
                 "bulletrov.run_size", "bulletrov.bench", "bulletrov.run_report", "bulletrov.ros.*", "bulletrov.gym.*",
                 "bulletrov.batch.*", "bulletrov.view.*", "bulletrov.sitl.*"]),
]

#: imports up the layers that are known and being mended (issue 19): each is (importer, imported). The
#: test fails on any other, and on an entry here that is mended (so the list only shrinks).
KNOWN_UPWARD: set[tuple[str, str]] = set()


def layer_of(module: str) -> int:
    """The index of ``module``'s layer in :data:`LAYERS` (KeyError for a module in none)."""
    best: tuple[int, int] | None = None  # (specificity, layer)
    for i, (_, members) in enumerate(LAYERS):
        for m in members:
            if m.endswith(".*"):
                package = m[:-2]
                if module == package or module.startswith(package + "."):
                    cand = (len(package), i)
                else:
                    continue
            elif m == module:
                cand = (10_000, i)
            else:
                continue
            if best is None or cand > best:
                best = cand
    if best is None:
        raise KeyError(module)
    return best[1]


def imports_of(path: Path, modules: set[str], type_only: bool = True) -> set[str]:
    """bulletrov modules imported by the file at ``path`` (``if TYPE_CHECKING:`` ones too, unless
    ``type_only`` is False)."""
    tree = ast.parse(path.read_text())
    me = module_name(path)
    package = me if path.name == "__init__.py" else me.rsplit(".", 1)[0]
    found: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and is_type_checking(node) and not type_only:
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name in modules:
                    found.add(a.name)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = package.split(".")
                parent = parent[:len(parent) - (node.level - 1)]
                base = ".".join(parent + ([base] if base else []))
            for a in node.names:
                sub = f"{base}.{a.name}"
                if sub in modules:
                    found.add(sub)
                elif base in modules:
                    found.add(base)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    found.discard(me)
    return found


def import_graph(type_only: bool = True) -> dict[str, set[str]]:
    files = {module_name(p): p for p in ROOT.rglob("*.py")}
    modules = set(files)
    graph = {m: imports_of(p, modules, type_only) for m, p in files.items()}
    # importing a.b.c runs a/__init__ and a/b/__init__ too, but an __init__ that imports its own
    # submodules is not a circle by itself: only the edges written in the files count
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def strong(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    import sys

    sys.setrecursionlimit(10000)
    for v in sorted(graph):
        if v not in index:
            strong(v)
    return out


def test_the_cycle_finder_finds_a_circle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_circles_in_the_package():
    found = cycles(import_graph())
    assert not found, "import circles: " + "; ".join(" <-> ".join(c) for c in found)


def test_the_layer_finder_takes_the_most_specific_entry():
    assert LAYERS[layer_of("bulletrov.control.paths")][0] == "model"
    assert LAYERS[layer_of("bulletrov.control.system")][0] == "components"
    assert LAYERS[layer_of("bulletrov.recording.outputs")][0] == "facade"
    assert LAYERS[layer_of("bulletrov")][0] == "facade"


def test_every_module_has_a_layer():
    missing = []
    for module in import_graph():
        try:
            layer_of(module)
        except KeyError:
            missing.append(module)
    assert not missing, f"modules in no layer of LAYERS: {', '.join(sorted(missing))}"


def test_no_import_runs_up_the_layers():
    graph = import_graph()
    upward = {(a, b) for a, targets in graph.items() for b in targets if layer_of(b) > layer_of(a)}
    new = sorted(upward - KNOWN_UPWARD)
    assert not new, "imports up the layers: " + "; ".join(
        f"{a} ({LAYERS[layer_of(a)][0]}) -> {b} ({LAYERS[layer_of(b)][0]})" for a, b in new)
    mended = sorted(KNOWN_UPWARD - upward)
    assert not mended, f"mended, take them off KNOWN_UPWARD: {mended}"
