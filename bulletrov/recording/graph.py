"""``bulletrov graph``: the module/topic graph of a scenario as a picture (like rqt_graph).

Modules are ellipses, topics boxes; arrows run from publishers to topics and from topics to readers.
The active loop (what the thrusters' topic depends on) is drawn in colour, the rest in grey.
"""

from __future__ import annotations

from pathlib import Path

from bulletrov.control.system import ControlSystem


def draw_graph(control: ControlSystem, path: Path, title: str = "") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Ellipse, FancyBboxPatch

    pub, sub, active = control.graph()
    thr = control.thruster_topic
    if thr:
        pub = pub + ([] if any(t == thr for _, t in pub) else [])
        sub = sub + [(thr, "thrusters")]
        active |= {"thrusters"}
    # columns: sources (nav/truth, sensors) 0, then modules by stage, each followed by its topics
    stages = sorted({s.module.stage for s in control.slots})
    col: dict[str, int] = {}
    for topic, _ in sub:
        if not any(t == topic for _, t in pub):
            col[topic] = 0
    for s in control.slots:
        c = 1 + 2 * stages.index(s.module.stage)
        col[s.module.name] = c
        for t in s.outputs.values():
            col[t] = max(col.get(t, 0), c + 1)
    col["thrusters"] = max(col.values(), default=0) + 1
    by_col: dict[int, list[str]] = {}
    for name, c in col.items():
        by_col.setdefault(c, []).append(name)
    pos = {}
    for c, names in by_col.items():
        for i, name in enumerate(sorted(names)):
            pos[name] = (c * 2.2, -(i - (len(names) - 1) / 2) * 1.1)
    modules = {s.module.name for s in control.slots} | {"thrusters"}
    fig, ax = plt.subplots(figsize=(max(8, 1.6 * len(by_col) + 2), max(4, 1.1 * max(len(v) for v in by_col.values()) + 2)))
    for a, b in pub + sub:
        on = a in active and b in active
        (x0, y0), (x1, y1) = pos[a], pos[b]
        ax.annotate("", xy=(x1 - 0.75, y1), xytext=(x0 + 0.75, y0),
                    arrowprops=dict(arrowstyle="->", color="tab:red" if on else "0.7", lw=2.0 if on else 1.0))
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
