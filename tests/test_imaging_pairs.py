"""Imaging sensors never disturb each other: every ordered pair of camera, depth camera and sonar (and two
of a kind) writes, for each sensor, the same bytes as that sensor alone (PNG frames, range and
segmentation images, the video, sonar pings and fans, the CSV indexes), on both renderers; and the same
again on a second run with the same seed.

Each sensor draws its own random stream (seeded from the scenario seed and its name) and its own
render context, so nothing of one may reach another's files. With the GL contexts not made current
per renderer, a sonar built before a camera reads the camera's framebuffer (1% of its cells echo,
some read 1e29, and run to run they differ), and a camera built before a sonar the sonar's."""

from __future__ import annotations

import itertools

import pytest
import yaml

from bulletrov.cli import main
from test_render import needs_gl

# over the default seabed, about 1 m above the bottom, looking forward and down (seabed_camera's path)
BASE = {"vehicle": "minerva", "world": "seabed", "engine": "bullet",
        "initial": {"position_ned": [-40, -20, 19], "euler_deg": [0, 0, 20], "velocity_body": [0.4, 0, 0, 0, 0, 0]},
        "simulation": {"dt": 0.01, "duration": 0.3, "seed": 3}, "inputs": {"rpm": [0, 0, 0, 800, 800]},
        "output": {"plots": False}}

#: one entry per kind; the second of a kind ("two cameras") differs in size and settings
SENSORS = {
    "camera": {"type": "camera", "name": "front", "mount": "camera", "rate": 10, "width": 64, "height": 48,
               "water": "ocean", "lamps": {"power": 0.6, "range": 4.0}, "video": True, "depth_image": True,
               "segmentation": True},
    "camera_b": {"type": "camera", "name": "wide", "mount": "camera", "rate": 20, "width": 48, "height": 40,
                 "fov_deg": 90, "water": "coastal", "exposure": 4.0},
    "depth_camera": {"type": "depth_camera", "name": "rgbd", "mount": "camera", "rate": 10, "width": 40,
                     "height": 32, "depth_noise": {"std": 0.01, "proportional": 0.01}},
    "sonar": {"type": "sonar", "name": "fls", "rate": 10, "beams": 48, "range_bins": 40,
              "noise": {"multiplicative": 0.1, "additive": 1e-7, "range": 0.02}},
    "sonar_b": {"type": "sonar", "name": "fwd", "rate": 20, "beams": 32, "range_bins": 32, "fov_deg": [90, 20],
                "range": [0.5, 20.0], "speckle": False},
}
KINDS = ("camera", "depth_camera", "sonar")
#: every ordered pair of kinds; a kind with itself is that kind and its second entry, both ways
PAIRS = [(a, b) for a, b in itertools.product(KINDS, KINDS) if a != b] + \
        [(k, f"{k}_b") for k in ("camera", "sonar")] + [(f"{k}_b", k) for k in ("camera", "sonar")]


def files_of(out, name):
    """{relative path: bytes} of every file a sensor called ``name`` wrote in the run folder ``out``."""
    found = {}
    for sub in ("camera", "sensors/sonar"):
        folder = out / sub
        if folder.is_dir():
            for p in sorted(folder.iterdir()):
                if p.name.startswith(f"{name}_") or p.name.startswith(f"{name}."):
                    found[f"{sub}/{p.name}"] = p.read_bytes()
    return found


def run_entries(tmp_path, tag, entries):
    """{sensor name: its files} of a run of BASE with these sensor entries."""
    path = tmp_path / f"{tag}.yaml"
    path.write_text(yaml.safe_dump({**BASE, "sensors": entries}))
    out = tmp_path / tag
    assert main(["run", str(path), "--out", str(out), "--no-plots", "--no-progress"]) == 0
    return {s["name"]: files_of(out, s["name"]) for s in entries}


def run(tmp_path, tag, keys, renderer):
    return run_entries(tmp_path, tag, [{**SENSORS[k], "renderer": renderer} for k in keys])


@pytest.mark.parametrize("renderer", [pytest.param("gl", marks=needs_gl), "tiny"])
def test_every_pair_of_imaging_sensors_writes_what_each_writes_alone(tmp_path, renderer):
    kinds = sorted({k for pair in PAIRS for k in pair})
    alone = {k: run(tmp_path, f"alone_{k}", [k], renderer)[SENSORS[k]["name"]] for k in kinds}
    for k, files in alone.items():
        assert any(f.endswith(".csv") for f in files) and len(files) > 3, (k, sorted(files))
    for a, b in PAIRS:
        both = run(tmp_path, f"{a}+{b}", [a, b], renderer)
        if (a, b) == ("sonar", "camera"):  # a second run, same seed: the same bytes
            assert run(tmp_path, "again", [a, b], renderer) == both
        for k in (a, b):
            got, want = both[SENSORS[k]["name"]], alone[k]
            assert sorted(got) == sorted(want), (a, b, k)
            differ = [f for f in want if got[f] != want[f]]
            assert not differ, f"{k} beside {a if k == b else b} ({a} built first): {differ[:4]}"


@needs_gl
def test_a_gl_sonar_beside_a_tiny_camera_and_the_other_way(tmp_path):
    """The two renderers side by side (a camera forced to TinyRenderer, a GL sonar; then the reverse)."""
    cam, son = {**SENSORS["camera"], "renderer": "tiny"}, {**SENSORS["sonar"], "renderer": "gl"}
    alone_cam = run_entries(tmp_path, "cam", [cam])["front"]
    alone_son = run_entries(tmp_path, "son", [son])["fls"]
    for tag, entries in (("cs", [cam, son]), ("sc", [son, cam])):
        both = run_entries(tmp_path, tag, entries)
        assert both["front"] == alone_cam and both["fls"] == alone_son, tag
    cam2, son2 = {**cam, "renderer": "gl"}, {**son, "renderer": "tiny"}
    alone_cam2 = run_entries(tmp_path, "cam2", [cam2])["front"]
    alone_son2 = run_entries(tmp_path, "son2", [son2])["fls"]
    both = run_entries(tmp_path, "sc2", [son2, cam2])
    assert both["front"] == alone_cam2 and both["fls"] == alone_son2

