"""Digests of every output file of every shipped scenario: the check that a change of structure keeps
every output byte.

    python benchmarks/output_digest.py --write before.json        # on the commit before the change
    python benchmarks/output_digest.py --compare before.json      # after it: lists every file that differs

Each scenario runs as ``bulletrov run NAME`` in a subprocess (its outputs in a temporary folder) for at
most ``--duration`` simulated seconds (the whole scenario with ``--duration 0``), plots included. The
digest is SHA-256 of each file's bytes; summary.json is compared without its wall-clock figures (they
differ from run to run), and the checkout's own folder in summary.json and scenario.resolved.yaml
(the installed paths of vehicles and URDFs) is written as ``<ROOT>``, so that two checkouts compare.
``--only`` picks scenarios by name; ``--set`` adds overrides to every run.

Besides the shipped scenarios it runs :data:`VARIANTS`, shipped scenarios with overrides, for the
image outputs no shipped scenario writes (the segmentation image and its bodies.csv, a camera of
another size); their names are ``SCENARIO@VARIANT``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: extra runs {name: (shipped scenario, overrides)} for outputs the shipped scenarios do not write
VARIANTS: dict[str, tuple[str, list[str]]] = {
    "seabed_camera@640x480_segmentation": ("seabed_camera", ["sensors.0.width=640", "sensors.0.height=480",
                                                             "sensors.0.segmentation=true"]),
}
WALL_CLOCK = ("wall_time", "real_time_factor", "steps_per_second", "compile_time", "max_lag", "kernels")


def _strip(d: object) -> object:
    if isinstance(d, dict):
        return {k: _strip(v) for k, v in d.items() if k not in WALL_CLOCK}
    if isinstance(d, list):
        return [_strip(v) for v in d]
    return d


def package_root() -> str:
    """The checkout (or install) folder of the bulletrov that ``sys.executable`` runs."""
    p = subprocess.run([sys.executable, "-c", "import bulletrov, pathlib; "
                        "print(pathlib.Path(bulletrov.__file__).resolve().parent.parent)"],
                       capture_output=True, text=True, check=True)
    return p.stdout.strip()


def folder_digest(folder: Path, root: str = "") -> dict[str, str]:
    """{relative path: sha256} of every file under ``folder`` (summary.json without wall-clock figures;
    ``root`` written as ``<ROOT>`` in the files that name installed paths)."""
    out = {}
    for f in sorted(folder.rglob("*")):
        if not f.is_file():
            continue
        data = f.read_bytes()
        if root and f.name in ("summary.json", "scenario.resolved.yaml"):
            data = data.replace(root.encode(), b"<ROOT>")
        if f.name == "summary.json":
            data = json.dumps(_strip(json.loads(data)), sort_keys=True).encode()
        out[str(f.relative_to(folder))] = hashlib.sha256(data).hexdigest()
    return out


def run_one(name: str, duration: float, sets: list[str], tmp: Path, root: str) -> tuple[str, dict[str, str], str]:
    out = tmp / name
    scenario, extra = VARIANTS.get(name, (name, []))
    cmd = [sys.executable, "-m", "bulletrov", "run", scenario, "--out", str(out), "--no-progress"]
    if duration > 0:
        cmd += ["--set", f"simulation.duration={duration:g}"]
    for s in [*extra, *sets]:
        cmd += ["--set", s]
    env = dict(os.environ, BULLETROV_JIT=os.environ.get("BULLETROV_JIT", "1"))
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=tmp)
    status = "ok" if p.returncode == 0 else f"exit {p.returncode}: {p.stderr.strip().splitlines()[-1:]}"
    return name, folder_digest(out, root) if out.exists() else {}, status


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--write", type=Path, help="write the digests here")
    g.add_argument("--compare", type=Path, help="compare with the digests written here")
    ap.add_argument("--duration", type=float, default=30.0, help="simulated seconds per scenario (0: whole)")
    ap.add_argument("--only", nargs="*", help="scenario or variant names (default: every shipped scenario and every variant)")
    ap.add_argument("--set", action="append", default=[], help="an override for every run")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    names = args.only or [*sorted(p.stem for p in (ROOT / "scenarios").glob("*.yaml")), *VARIANTS]
    root = package_root()
    with tempfile.TemporaryDirectory() as tmp, ThreadPoolExecutor(args.jobs) as pool:
        results = list(pool.map(lambda n: run_one(n, args.duration, args.set, Path(tmp), root), names))
    got = {name: {"status": status, "files": files} for name, files, status in results}
    if args.write:
        args.write.write_text(json.dumps({"duration": args.duration, "sets": args.set, "runs": got}, indent=1))
        for name, r in got.items():
            print(f"{name}: {r['status']}, {len(r['files'])} files")
        return 0
    before = json.loads(args.compare.read_text())
    if before["duration"] != args.duration or before["sets"] != args.set:
        print(f"note: {args.compare} was written with duration {before['duration']} and sets {before['sets']}")
    differ = 0
    for name, r in got.items():
        old = before["runs"].get(name)
        if old is None:
            print(f"{name}: new (no digest before)")
            continue
        bad = sorted(f for f in set(old["files"]) | set(r["files"]) if old["files"].get(f) != r["files"].get(f))
        if old["status"] != r["status"]:
            bad.insert(0, f"status {old['status']} -> {r['status']}")
        differ += bool(bad)
        print(f"{name}: {'same bytes' if not bad else 'DIFFERS: ' + ', '.join(bad[:8])}"
              f" ({len(r['files'])} files)")
    print(f"{differ} of {len(got)} scenarios differ")
    return 1 if differ else 0


if __name__ == "__main__":
    raise SystemExit(main())
