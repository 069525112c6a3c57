"""``bulletrov graph``: the module/topic graph of a scenario as a picture (like rqt_graph).

Modules are ellipses, topics boxes; arrows run from publishers to topics and from topics to readers.
The active loop (what the thrusters' topic depends on) is drawn in colour, the rest in grey.
"""

from __future__ import annotations

from pathlib import Path

from bulletrov.control.system import ControlSystem


COLUMN_WIDTH = 2.2  #: horizontal distance between layers
ROW_HEIGHT = 1.1


def layered_layout(edges: list[tuple[str, str]], sweeps: int = 4) -> dict[str, tuple[float, float]]:
    """Positions of a directed graph in layers (Sugiyama-style): each node one layer right of its furthest
    predecessor, each layer ordered by its neighbours' mean row, sweeping both ways; cycles cut off."""
    nodes = sorted({n for e in edges for n in e})
    layer = {n: 0 for n in nodes}
    for _ in range(len(nodes)):  # longest path; at most len(nodes) rounds (a cycle stops growing there)
        changed = False
        for a, b in edges:
            if layer[b] < layer[a] + 1 and layer[a] + 1 < len(nodes):
                layer[b] = layer[a] + 1
                changed = True
        if not changed:
            break
    rows: dict[int, list[str]] = {}
    for n in nodes:
        rows.setdefault(layer[n], []).append(n)
    preds = {n: [a for a, b in edges if b == n] for n in nodes}
    succs = {n: [b for a, b in edges if a == n] for n in nodes}

    def order(layers: list[int], neighbours: dict[str, list[str]]) -> None:
        for c in layers:
            index = {n: i for r in rows.values() for i, n in enumerate(r)}
            rows[c].sort(key=lambda n: (sum(index[m] for m in neighbours[n]) / len(neighbours[n])
                                        if neighbours[n] else index[n], n))

    cols = sorted(rows)
    for _ in range(sweeps):
        order(cols[1:], preds)
        order(cols[-2::-1], succs)
    pos = {}
    for c, names in rows.items():
        for i, name in enumerate(names):
            pos[name] = (c * COLUMN_WIDTH, -(i - (len(names) - 1) / 2) * ROW_HEIGHT)
    return pos


def draw_graph(control: ControlSystem, path: Path, title: str = "") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Ellipse, FancyBboxPatch

    pub, sub, active = control.graph()
    thr = control.thruster_topic
    if thr:
        sub = sub + [(thr, "thrusters")]
        active |= {"thrusters"}
    pos = layered_layout(pub + sub)
    by_col: dict[float, list[str]] = {}
    for name, (x, _) in pos.items():
        by_col.setdefault(x, []).append(name)
    modules = {s.module.name for s in control.slots} | {"thrusters"}
    fig, ax = plt.subplots(figsize=(max(8, 1.6 * len(by_col) + 2), max(4, 1.1 * max(len(v) for v in by_col.values()) + 2)))
    for a, b in pub + sub:
        on = a in active and b in active
        (x0, y0), (x1, y1) = pos[a], pos[b]
        long = abs(x1 - x0) > COLUMN_WIDTH + 1e-9  # skips a column: bend it round the nodes in between
        ax.annotate("", xy=(x1 - 0.75, y1), xytext=(x0 + 0.75, y0),
                    arrowprops=dict(arrowstyle="->", color="tab:red" if on else "0.7", lw=2.0 if on else 1.0,
                                    connectionstyle="arc3,rad=-0.25" if long else "arc3,rad=0"))
    for name, (x, y) in pos.items():
        on = name in active
        face = ("#ffd9b3" if name in modules else "#cfe8ff") if on else "0.95"
        edge = "tab:red" if on else "0.6"
        if name in modules:
            ax.add_patch(Ellipse((x, y), 1.5, 0.7, facecolor=face, edgecolor=edge, lw=1.5))
        else:
            ax.add_patch(FancyBboxPatch((x - 0.75, y - 0.3), 1.5, 0.6, boxstyle="square,pad=0", facecolor=face,
                                        edgecolor=edge, lw=1.5))
        ax.text(x, y, name, ha="center", va="center", fontsize=8, color="black" if on else "0.45")
    xs = [p[0] for p in pos.values()]
    ys = [p[1] for p in pos.values()]
    ax.set_xlim(min(xs) - 1.2, max(xs) + 1.2)
    ax.set_ylim(min(ys) - 1.0, max(ys) + 1.0)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title(title or "modules (ellipses) and topics (boxes); the active loop in colour", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
