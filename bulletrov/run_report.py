"""``bulletrov report RUN_DIR``: one self-contained HTML file of a run folder, for a CI artifact or a
reviewer's browser, with no external resource (every image a ``data:`` URI, the style inline, no
script, a Content-Security-Policy that lets the page load nothing else).

What it holds: the run's summary as tables, every PNG plot of the folder, the resolved scenario, a
strip of camera frames and sonar fans (at most :data:`STRIP_FRAMES` per sensor, evenly spread over the
run, scaled to at most :data:`THUMB_WIDTH` pixels wide and JPEG-encoded, so a long run's report stays a
few MB), and the contacts per body touched. A folder of several vehicles (``DIR/NAME/``) gets a
section per vehicle after the fleet's own; so does a ``bulletrov compare`` folder (``bullet/``,
``reference/``). The folder is only read.
"""

from __future__ import annotations

import base64
import csv
import html
import json
import math
import os
from pathlib import Path
from typing import Any, Iterable

from bulletrov.errors import ConfigError

STRIP_FRAMES = 12  #: camera frames or sonar fans shown per sensor at most
THUMB_WIDTH = 320  #: [px] widest frame of a strip
JPEG_QUALITY = 85
#: plots of a folder, in the order shown (then any other PNG at its top level, by name)
PLOT_ORDER = ("fleet.png", "plot.png", "control.png", "compare.png", "live.png", "graph.png")
MAX_SUMMARY_ROWS = 200  #: a list in summary.json shows at most this many rows (the rest counted)

STYLE = """
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; margin: 1.5em auto; max-width: 1400px;
       padding: 0 1em; color: #1d232a; background: #fff; }
h1 { font-size: 1.5em; margin-bottom: 0.2em; } h2 { border-bottom: 1px solid #ccd; padding-bottom: 0.2em; margin-top: 1.6em; }
h3 { margin-top: 1.2em; } .meta { color: #556; margin-top: 0; }
nav a { margin-right: 1em; }
table { border-collapse: collapse; margin: 0.4em 0; font-size: 0.9em; }
td, th { border: 1px solid #d5d9e0; padding: 0.15em 0.6em; text-align: left; vertical-align: top; }
th { background: #f1f3f6; } td.num { text-align: right; font-variant-numeric: tabular-nums; }
img.plot { max-width: 100%; height: auto; border: 1px solid #e2e5ea; margin: 0.3em 0; }
.strip { display: flex; flex-wrap: wrap; gap: 6px; }
.strip figure { margin: 0; } .strip figcaption { font-size: 0.8em; color: #556; text-align: center; }
.strip img { display: block; border: 1px solid #e2e5ea; }
pre { background: #f6f7f9; padding: 0.8em; overflow-x: auto; font-size: 0.85em; }
.status-ok { color: #176c2e; } .status-error, .status-interrupted { color: #a3141b; }
"""


# -- reading the folder -----------------------------------------------------------------------------
def check_run_folder(run_dir: Path) -> None:
    """Refuse what is not a run folder (ConfigError: one line, exit 2)."""
    if not run_dir.exists():
        raise ConfigError("no such folder", run_dir)
    if not run_dir.is_dir():
        raise ConfigError("not a folder (give the run's output folder)", run_dir)
    if not ((run_dir / "summary.json").is_file() or (run_dir / "compare.json").is_file()):
        raise ConfigError("not a bulletrov run folder (no summary.json or compare.json)", run_dir)


def _json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as e:
        raise ConfigError(f"cannot be read as JSON: {e}", path) from None


def data_uri(data: bytes, mime: str) -> str:
    return f"data:{mime};base64,{base64.b64encode(data).decode('ascii')}"


def thumbnail(path: Path, width: int = THUMB_WIDTH) -> str | None:
    """A JPEG data URI of an image file scaled to at most ``width`` pixels wide (None if unreadable)."""
    import cv2

    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        return None
    h, w = img.shape[:2]
    if w > width:
        img = cv2.resize(img, (width, max(1, round(h * width / w))), interpolation=cv2.INTER_AREA)
    ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])
    return data_uri(buf.tobytes(), "image/jpeg") if ok else None


def spread(n: int, k: int) -> list[int]:
    """At most ``k`` indices of ``n`` items, evenly spread, the first and the last among them."""
    if n <= k:
        return list(range(n))
    if k == 1:
        return [0]
    return sorted({round(i * (n - 1) / (k - 1)) for i in range(k)})


def image_index(index_csv: Path, column: str) -> list[tuple[float, str]]:
    """(t, file) of an imaging sensor's index (``camera/NAME.csv``: file; ``sensors/sonar/NAME.csv``:
    png), rows without a file left out."""
    out = []
    with open(index_csv, newline="") as f:
        for row in csv.DictReader(f):
            name = row.get(column) or ""
            if name:
                try:
                    out.append((float(row["t"]), name))
                except (KeyError, ValueError):
                    continue
    return out


def strips(folder: Path) -> list[tuple[str, list[tuple[float, str]]]]:
    """(title, [(t, data URI), ...]) per camera and per sonar of a run folder."""
    found = []
    for kind, sub, column in (("camera", "camera", "file"), ("sonar", "sensors/sonar", "png")):
        base = folder / sub
        if not base.is_dir():
            continue
        for index in sorted(base.glob("*.csv")):
            if index.name.endswith("_bodies.csv"):
                continue
            try:
                frames = image_index(index, column)
            except (OSError, csv.Error):
                continue
            shown = []
            for i in spread(len(frames), STRIP_FRAMES):
                t, name = frames[i]
                uri = thumbnail(base / name)
                if uri is not None:
                    shown.append((t, uri))
            if shown:
                found.append((f"{kind} {index.stem} ({len(frames)} images, {len(shown)} shown)", shown))
    return found


def contact_table(path: Path) -> tuple[list[str], list[list[Any]]]:
    """Contacts per body (or pair) touched, from a ``contacts.csv`` read as a stream: points, first
    and last time, largest normal force, where the first was."""
    groups: dict[tuple[str, ...], dict[str, Any]] = {}
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        pair = "body_a" in (reader.fieldnames or [])
        for row in reader:
            try:
                key = (row["body_a"], row["body_b"]) if pair else (row["other_body"],)
                t, fn = float(row["t"]), float(row["normal_force"])
                where = (float(row["north"]), float(row["east"]), float(row["down"]))
            except (KeyError, ValueError, TypeError):
                continue
            g = groups.get(key)
            if g is None:
                groups[key] = {"points": 1, "first": t, "last": t, "force": fn, "where": where}
            else:
                g["points"] += 1
                g["last"] = t
                g["force"] = max(g["force"], fn)
    head = (["body a", "body b"] if any(len(k) == 2 for k in groups) else ["body"]) + [
        "points", "first t [s]", "last t [s]", "largest normal force [N]", "first at north, east, down [m]"]
    rows = [[*k, g["points"], g["first"], g["last"], g["force"], ", ".join(f"{v:.2f}" for v in g["where"])]
            for k, g in groups.items()]
    return head, rows


# -- HTML -------------------------------------------------------------------------------------------
def esc(value: Any) -> str:
    return html.escape(str(value), quote=True)


def fmt(value: Any) -> str:
    """A summary value as text: floats to 6 significant digits, None as a dash."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.6g}" if math.isfinite(value) else str(value)
    return str(value)


def _cell(value: Any) -> str:
    cls = ' class="num"' if isinstance(value, (int, float)) and not isinstance(value, bool) else ""
    return f"<td{cls}>{esc(fmt(value))}</td>"


def table(head: list[str], rows: Iterable[list[Any]]) -> str:
    body = "".join("<tr>" + "".join(_cell(v) for v in row) + "</tr>" for row in rows)
    return "<table><tr>" + "".join(f"<th>{esc(h)}</th>" for h in head) + "</tr>" + body + "</table>"


def value_html(value: Any) -> str:
    """A summary.json value: a mapping as a key/value table, a list of mappings as a table with a
    column per key, other lists inline."""
    if isinstance(value, dict):
        if not value:
            return "-"
        return "<table>" + "".join(f"<tr><th>{esc(k)}</th>{_value_cell(v, str(k))}</tr>" for k, v in value.items()) + "</table>"
    if isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
        columns = list(dict.fromkeys(k for v in value for k in v))
        shown = value[:MAX_SUMMARY_ROWS]
        more = f"<p>... and {len(value) - len(shown)} more</p>" if len(value) > len(shown) else ""
        return table(columns, ([v.get(c) for c in columns] for v in shown)) + more
    if isinstance(value, list):
        return esc(", ".join(fmt(v) for v in value[:MAX_SUMMARY_ROWS])) or "-"
    return esc(fmt(value))


ANGLES = ("roll", "pitch", "yaw")  #: summary keys in radians, shown in degrees beside


def _value_cell(value: Any, key: str = "") -> str:
    if isinstance(value, (dict, list)):
        return f"<td>{value_html(value)}</td>"
    if key in ANGLES and isinstance(value, float) and math.isfinite(value):
        return f'<td class="num">{esc(fmt(value))} rad ({math.degrees(value):.2f} deg)</td>'
    return _cell(value)


def img(uri: str, alt: str, cls: str = "plot", width: int | None = None) -> str:
    size = f' width="{width}"' if width else ""
    return f'<img class="{cls}" src="{uri}" alt="{esc(alt)}"{size}>'


def plot_files(folder: Path) -> list[Path]:
    pngs = {p.name: p for p in folder.glob("*.png") if p.is_file()}
    first = [pngs.pop(name) for name in PLOT_ORDER if name in pngs]
    return first + [pngs[name] for name in sorted(pngs)]


def folder_section(folder: Path, title: str, anchor: str, summary: dict[str, Any] | None, level: int = 2) -> str:
    """The section of one run folder: its summary, plots, camera and sonar strips, contacts."""
    h, sub = f"h{level}", f"h{level + 1}"
    parts = [f'<section id="{esc(anchor)}"><{h}>{esc(title)}</{h}>']
    if summary and summary.get("status") is not None:
        status = summary["status"]
        parts.append(f'<p class="meta">status <b class="status-{esc(status)}">{esc(status)}</b>'
                     + (f": {esc(summary['error'])}" if summary.get("error") else "") + "</p>")
    plots = plot_files(folder)
    if plots:
        parts.append(f"<{sub}>Plots</{sub}>")
        parts.extend(f"<figure>{img(data_uri(p.read_bytes(), 'image/png'), p.name)}"
                     f"<figcaption>{esc(p.name)}</figcaption></figure>" for p in plots)
    for caption, frames in strips(folder):
        parts.append(f"<{sub}>{esc(caption)}</{sub}><div class=\"strip\">" + "".join(
            f"<figure>{img(uri, f'{caption} at t = {t:g} s', cls='frame')}<figcaption>t = {t:g} s</figcaption></figure>"
            for t, uri in frames) + "</div>")
    contacts = folder / "contacts.csv"
    if contacts.is_file():
        head, rows = contact_table(contacts)
        parts.append(f"<{sub}>Contacts</{sub}>" + (table(head, rows) if rows else "<p>none</p>"))
    if summary:
        parts.append(f"<details open><summary><{sub} style=\"display:inline\">Summary (summary.json)</{sub}></summary>"
                     + value_html({k: v for k, v in summary.items() if k != "vehicles"}) + "</details>")
    parts.append("</section>")
    return "".join(parts)


def scenario_name(run_dir: Path, summary: dict[str, Any] | None) -> str:
    """The scenario's file name (never an installed path)."""
    label = (summary or {}).get("scenario")
    return Path(str(label)).name if label else run_dir.resolve().name


def build_report(run_dir: Path) -> str:
    """The HTML text of the report of ``run_dir`` (checked first: :func:`check_run_folder`)."""
    run_dir = Path(run_dir)
    check_run_folder(run_dir)
    summary = _json(run_dir / "summary.json") if (run_dir / "summary.json").is_file() else None
    compare = _json(run_dir / "compare.json") if (run_dir / "compare.json").is_file() else None
    subs = sorted(p for p in run_dir.iterdir() if p.is_dir() and (p / "summary.json").is_file())
    if summary is None and subs:
        summary_of_first = _json(subs[0] / "summary.json")
        name = scenario_name(run_dir, summary_of_first)
    else:
        name = scenario_name(run_dir, summary)
    vehicles = list((summary or {}).get("vehicles") or {})
    meta = []
    if summary:
        meta.append(f"{summary.get('engine', '?')} engine")
        if isinstance(summary.get("simulated_time"), (int, float)):
            meta.append(f"{summary['simulated_time']:g} s simulated")
        if summary.get("steps") is not None:
            meta.append(f"{summary['steps']} steps")
        if vehicles:
            meta.append(f"{len(vehicles)} vehicles")
    elif compare is not None:
        meta.append("bullet against reference (bulletrov compare)")
    from bulletrov.cli_args import version

    meta.append(f"bulletrov {version()}")
    nav = ['<a href="#run">run</a>'] + [f'<a href="#{esc(p.name)}">{esc(p.name)}</a>' for p in subs] + [
        '<a href="#scenario">scenario</a>']
    body = [f"<h1>{esc(name)}</h1>", f'<p class="meta">{esc(" - ".join(meta))}</p>', "<nav>" + "".join(nav) + "</nav>"]
    top_title = "Fleet" if vehicles else ("Comparison" if compare is not None and summary is None else "Run")
    body.append(folder_section(run_dir, top_title, "run", summary))
    if compare is not None:
        body.append("<h3>Largest |difference|</h3>" + value_html(compare))
    for p in subs:
        body.append(folder_section(p, p.name, p.name, _json(p / "summary.json")))
    resolved = run_dir / "scenario.resolved.yaml"
    if not resolved.is_file() and subs:
        resolved = subs[0] / "scenario.resolved.yaml"
    if resolved.is_file():
        body.append('<section id="scenario"><h2>Resolved scenario</h2><details open><summary>scenario.resolved.yaml'
                    f"</summary><pre>{esc(resolved.read_text(errors='replace'))}</pre></details></section>")
    csp = "default-src 'none'; img-src data:; style-src 'unsafe-inline'"
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f'<meta http-equiv="Content-Security-Policy" content="{csp}">'
            '<meta name="viewport" content="width=device-width, initial-scale=1">'
            f"<title>{esc(name)}: bulletrov report</title><style>{STYLE}</style></head>"
            f"<body>{''.join(body)}</body></html>\n")


def write_report(run_dir: Path, out: Path | None = None) -> Path:
    """Write the report of ``run_dir`` to ``out`` (default ``RUN_DIR/report.html``), whole or not at
    all (written beside and renamed); returns its path."""
    run_dir = Path(run_dir)
    check_run_folder(run_dir)
    out = Path(out) if out is not None else run_dir / "report.html"
    if out.is_dir():
        raise ConfigError("is a folder: give the report's file name", out)
    if not out.parent.is_dir():
        raise ConfigError("its folder does not exist", out)
    text = build_report(run_dir)
    tmp = out.with_name(f".{out.name}.{os.getpid()}.tmp")
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, out)
    except OSError as e:
        tmp.unlink(missing_ok=True)
        raise ConfigError(f"cannot be written: {e.strerror or e}", out) from None
    return out
