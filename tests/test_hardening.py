"""Hostile and careless input (issue 9): command-line arguments, YAML files and values, error key paths,
and a plain (non-editable) install of the wheel."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest

from bulletrov.config import load_scenario, load_scenario_dict
from bulletrov.errors import ConfigError
from bulletrov.fields import user_key_path
from bulletrov.resources import data_dir, shipped_names
from bulletrov.yamlio import ALIAS_BUDGET, MAX_DEPTH, MAX_FILE_BYTES, loads, read_mapping
from conftest import stderr_lines

ROOT = Path(__file__).resolve().parent.parent


def bulletrov(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "bulletrov", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300)


def assert_bad_input(r: subprocess.CompletedProcess[str], out: Path | None) -> str:
    """Exit 2, exactly one line on stderr, no traceback, nothing written; returns the line."""
    lines = stderr_lines(r.stderr)
    assert r.returncode == 2, r.stderr
    assert len(lines) == 1, r.stderr
    assert "Traceback" not in r.stderr + r.stdout
    assert lines[0].startswith("bulletrov: ")
    if out is not None:
        assert not out.exists() or not any(out.iterdir())
    return lines[0]


# --------------------------------------------------------------------------------------------------
# Command-line arguments

BAD_ARGUMENTS = {
    "capture --at nan": (["capture", "demo", "--at", "nan"], "--at"),
    "capture --at inf": (["capture", "demo", "--at", "inf"], "--at"),
    "capture --at -1": (["capture", "demo", "--at", "-1"], "--at"),
    "capture --at 1,x": (["capture", "demo", "--at", "1,x"], "--at"),
    "bench --steps -5": (["bench", "--steps", "-5"], "--steps"),
    "bench --steps 0": (["bench", "--steps", "0"], "--steps"),
    "bench --repeats 0": (["bench", "--repeats", "0"], "--repeats"),
    "batch --jobs 0": (["batch", "demo", "--jobs", "0"], "--jobs"),
    "batch --seeds 5-2": (["batch", "demo", "--seeds", "5-2"], "--seeds"),
    "batch --seeds x": (["batch", "demo", "--seeds", "x"], "--seeds"),
    "batch --seeds -1": (["batch", "demo", "--seeds", "-1"], "--seeds"),
    "no command": ([], "command"),
}


@pytest.mark.parametrize("case", list(BAD_ARGUMENTS))
def test_a_bad_argument_is_one_line_and_exit_2(case, tmp_path):
    args, option = BAD_ARGUMENTS[case]
    out = tmp_path / "out"
    if args and args[0] != "bench":
        args = [*args, "--out", str(out)]
    line = assert_bad_input(bulletrov(*args, cwd=tmp_path), out)
    assert option in line
    assert not (tmp_path / "runs").exists()


def test_version(tmp_path):
    r = bulletrov("--version", cwd=tmp_path)
    assert r.returncode == 0 and r.stdout.split() == ["bulletrov", __import__("bulletrov").__version__]


# --------------------------------------------------------------------------------------------------
# YAML: numbers as YAML 1.2 reads them

@pytest.mark.parametrize("text, value", [("5e-4", 5e-4), ("1e3", 1e3), ("1.0e9", 1e9), ("-1.5E+2", -150.0),
                                         ("+2E2", 200.0), (".5e1", 5.0), ("1.5", 1.5), ("[1e3, 2e-2]", [1e3, 2e-2])])
def test_scientific_notation_is_a_float(text, value):
    got = loads(text)
    assert got == value and all(isinstance(v, float) for v in (got if isinstance(got, list) else [got]))


@pytest.mark.parametrize("text, value", [("3", 3), ("-7", -7), ("1_000", 1000), ("1e", "1e"), ("e3", "e3"),
                                         ("1.2.3", "1.2.3"), ("1e-3.5", "1e-3.5"), ("'1e3'", "1e3")])
def test_other_scalars_keep_their_type(text, value):
    got = loads(text)
    assert got == value and type(got) is type(value)


def test_scientific_notation_in_files_and_set(tmp_path):
    (tmp_path / "s.yaml").write_text("simulation: {dt: 1e-2, duration: 2E1}\n"
                                     "sensors:\n  - {type: imu, rate: 1e2, noise: {specific_force: "
                                     "{density: 0.002, random_walk: 5e-4}}}\n")
    s = load_scenario(tmp_path / "s.yaml", ["simulation.duration=1e3", "environment.water_density=1.025e3"])
    assert s.config.simulation.dt == 0.01 and s.config.simulation.duration == 1000.0
    assert s.config.environment.water_density == 1025.0
    assert s.sensors[0].rate == 100.0


# --------------------------------------------------------------------------------------------------
# YAML: structure and limits

def _bomb(levels: int = 9) -> str:
    lines = ["a0: &a0 [1, 1, 1, 1, 1, 1, 1, 1, 1]"]
    for i in range(1, levels):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]")
    return "\n".join(lines) + "\n"


def test_duplicate_keys_name_the_key_and_line(tmp_path):
    f = tmp_path / "d.yaml"
    f.write_text("vehicle: minerva\nsimulation:\n  dt: 0.01\n  duration: 5\n  dt: 0.02\n")
    with pytest.raises(ConfigError) as e:
        read_mapping(f)
    assert str(e.value) == f"{f}: line 5: duplicate key 'dt'"


def test_merge_keys_are_not_duplicates():
    assert loads("base: &b {x: 1, y: 2}\nc: {<<: *b, x: 3}\n") == {"base": {"x": 1, "y": 2}, "c": {"x": 3, "y": 2}}


def test_an_alias_bomb_is_refused_by_the_alias_budget():
    with pytest.raises(ConfigError) as e:
        loads(_bomb(), "bomb.yaml")
    assert f"alias budget of {ALIAS_BUDGET} nodes" in str(e.value)
    loads(_bomb(levels=3))  # 9^3 nodes: within the budget


def test_recursive_alias_and_deep_nesting_are_refused():
    with pytest.raises(ConfigError, match="recursive alias"):
        loads("a: &a [1, *a]\n")
    with pytest.raises(ConfigError, match=f"deeper than {MAX_DEPTH}"):
        loads("[" * (MAX_DEPTH + 1) + "]" * (MAX_DEPTH + 1))


def test_an_oversized_file_is_refused_before_parsing(tmp_path):
    f = tmp_path / "big.yaml"
    f.write_text("a: [" + "1, " * (MAX_FILE_BYTES // 3) + "1]\n")
    with pytest.raises(ConfigError, match="larger than the limit of 1 MB for input files"):
        read_mapping(f)


def test_messages_quote_only_an_excerpt():
    with pytest.raises(ConfigError) as e:
        load_scenario_dict({"simulation": {"duration": "x" * 100_000}})
    assert len(str(e.value)) < 200 and "simulation.duration" in str(e.value)


BAD_FILES = {
    "empty": ("", "the file is empty"),
    "only a comment": ("# nothing\n", "the file is empty"),
    "a list": ("- 1\n- 2\n", "expected a mapping"),
    "a string": ("hello\n", "expected a mapping"),
    "duplicate key": ("vehicle: minerva\nvehicle: minerva\n", "line 2: duplicate key 'vehicle'"),
    "alias bomb": (_bomb(), "alias budget"),
    "syntax": ("a: [1, 2\n", "YAML syntax error"),
}


@pytest.mark.parametrize("case", list(BAD_FILES))
def test_a_bad_scenario_file_is_one_line_and_exit_2(case, tmp_path):
    text, expected = BAD_FILES[case]
    (tmp_path / "s.yaml").write_text(text)
    out = tmp_path / "out"
    line = assert_bad_input(bulletrov("run", "s.yaml", "--out", str(out), "--no-progress", cwd=tmp_path), out)
    assert "s.yaml: " in line and expected in line


def test_a_too_large_scenario_file_is_one_line_and_exit_2(tmp_path):
    (tmp_path / "s.yaml").write_text("# padding\n" * (MAX_FILE_BYTES // 10 + 1))
    out = tmp_path / "out"
    line = assert_bad_input(bulletrov("run", "s.yaml", "--out", str(out), cwd=tmp_path), out)
    assert "limit of 1 MB for scenario files" in line


def test_a_bad_world_file_names_the_world_file(tmp_path):
    (tmp_path / "w.yaml").write_text("name: w\nname: w\n")
    (tmp_path / "s.yaml").write_text("world: w.yaml\nsimulation: {duration: 1}\n")
    out = tmp_path / "out"
    line = assert_bad_input(bulletrov("run", "s.yaml", "--out", str(out), cwd=tmp_path), out)
    assert "w.yaml: line 2: duplicate key 'name'" in line


BAD_VALUES = {
    "--set duplicate": (["run", "demo", "--set", "environment={gravity: 9.8, gravity: 9.81}"], "duplicate key"),
    "--set bomb": (["run", "demo", "--set", "inputs.rpm=" + _bomb().replace("\n", ", ").join("{}")],
                   "alias budget"),
    "--vary bomb": (["batch", "demo", "--vary", "inputs.rpm=" + _bomb().replace("\n", ", ").join("{}")],
                    "alias budget"),
    "--set long value": (["run", "demo", "--set", "simulation.duration=" + "y" * 10_000], "expected a number"),
}


@pytest.mark.parametrize("case", list(BAD_VALUES))
def test_a_bad_command_line_value_is_one_line_and_exit_2(case, tmp_path):
    args, expected = BAD_VALUES[case]
    out = tmp_path / "out"
    line = assert_bad_input(bulletrov(*args, "--out", str(out), cwd=tmp_path), out)
    assert expected in line and len(line) < 300


# --------------------------------------------------------------------------------------------------
# Runs that must not start, or must stop: subprocess cases of the issue's other items. Each prepares
# tmp_path (files, a folder to run into) and gives the arguments after ``run``, the exit code and what
# the one stderr line says.

BLOCK_WORLD = "name: blocks\nobstacles:\n  - {type: box, name: block, position_ned: [0, 0, 12], size: [20, 20, 4]}\n"
NOISE = "{imu: {type: imu, rate: 100, noise: {specific_force: {density: 0.002, random_walk: -1}}}}"
RUN_CASES = {
    "out is a file": ({"out": "x"}, [], 2, "is a file, not a folder"),
    "out under a file": ({"f": "x"}, ["--out", "f/sub"], 2, "f/sub"),
    "out holds other files": ({"out/notes.txt": "mine"}, [], 2, "--overwrite"),
    "start under the seabed": ({}, ["--set", "world=flat_seabed", "--set", "initial.position_ned=[0, 0, 21.4]"],
                               2, "initial.position_ned: the vehicle starts 1.80 m inside the seabed"),
    "start inside an obstacle": ({"w.yaml": BLOCK_WORLD},
                                 ["--set", "world={tmp}/w.yaml", "--set", "initial.position_ned=[0, 0, 10.1]"],
                                 2, "initial.position_ned: the vehicle starts 0.50 m inside block"),
    "dt beyond the stable step": ({}, ["--set", "simulation.dt=1.0"], 2,
                                  "simulation.dt: 1 s is beyond the stable step of vehicle minerva"),
    "dt beyond on the reference engine": ({}, ["--engine", "reference", "--set", "simulation.dt=0.6"], 2,
                                          "at most 0.511 s"),
    "a noise key path": ({}, ["--set", "sensors=" + NOISE.replace("imu: {type", "{type").join("[]")[1:-1]
                              .replace("{{", "[{").replace("}}}}", "}}}]")], 2,
                         "sensors.0.noise.specific_force.random_walk"),
    "an infinite force": ({}, ["--set", "inputs.wrench_body=[1.0e+300, 0, 0, 0, 0, 0]"], 1,
                          "diverged at t = 0.01 s"),
}


@pytest.mark.parametrize("case", list(RUN_CASES))
def test_a_run_that_must_not_go_on_is_one_line(case, tmp_path):
    files, args, code, expected = RUN_CASES[case]
    for name, text in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    out = tmp_path / "out"
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    if "--out" not in args:
        args = [*args, "--out", str(out)]
    before = sorted(p.name for p in out.iterdir()) if out.is_dir() else None
    r = bulletrov("run", "demo", *args, "--set", "simulation.duration=2", "--no-progress", cwd=tmp_path)
    lines = stderr_lines(r.stderr)
    assert r.returncode == code and len(lines) == 1, r.stderr
    assert "Traceback" not in r.stderr + r.stdout and lines[0].startswith("bulletrov: ")
    assert expected in lines[0]
    if code == 2:  # nothing written (a folder of the user's stays as it was)
        assert (sorted(p.name for p in out.iterdir()) if out.is_dir() else None) == before
    else:  # the log up to the stop, without the unphysical row
        rows = (out / "timeseries.csv").read_text().splitlines()[1:]
        assert [r.split(",")[0] for r in rows] == ["0"]  # t = 0 was physical, t = 0.01 s was not
        assert json.loads((out / "summary.json").read_text())["status"] == "error"


# --------------------------------------------------------------------------------------------------
# Clean key paths

@pytest.mark.parametrize("raw, key", [
    # a dict of validated specs: pydantic adds "dict[str,function-after[_check(), NoiseSpec]]"
    ({"sensors": [{"type": "imu", "rate": 100, "noise": {"specific_force": {"density": 0.002,
                                                                              "random_walk": "x"}}}]},
     "sensors.0.noise.specific_force.random_walk"),
    # a union member (MountConfig | str): pydantic adds "MountConfig"
    ({"sensors": [{"type": "camera", "rate": 5, "mount": [1, 2]}]}, "sensors.0.mount"),
    # a union member (str | dict): pydantic adds "str"
    ({"vehicle": 5}, "vehicle"),
    # a list index
    ({"inputs": {"schedule": [{"t": 0, "rpm": [0, 0, 0, 0, 0]}, {"t": 1, "rpm": "a"}]}}, "inputs.schedule.1.rpm"),
    # the user's own key that looks like a class name is kept
    ({"vehicle": {"base": "minerva", "mounts": {"Camera": {"position": [1, 2]}}}}, "vehicle.mounts.Camera.position"),
])
def test_error_key_paths_are_the_users(raw, key):
    with pytest.raises(ConfigError) as e:
        load_scenario_dict(raw)
    assert e.value.key == key


def test_key_path_without_the_data_drops_pydantic_segments():
    loc = ("noise", "dict[str,function-after[_check(), NoiseSpec]]", "specific_force", "random_walk")
    assert user_key_path(loc) == ["noise", "specific_force", "random_walk"]
    assert user_key_path(("modules", 3, "tagged-union[A,B]", "Gains", "kp")) == ["modules", "3", "kp"]


# --------------------------------------------------------------------------------------------------
# Shipped files and a plain install

def test_shipped_data_folders_are_real_folders():
    for kind in ("urdf", "vehicles", "worlds", "scenarios"):
        d = data_dir(kind)
        assert d.is_dir() and "MultiplexedPath" not in str(d)
    assert "demo" in shipped_names("scenarios") and "minerva" in shipped_names("vehicles")


@pytest.mark.slow
def test_the_wheel_installed_plainly_runs_the_demo_by_name(tmp_path):
    """Build the wheel, install it (without dependencies) into a new venv that sees this interpreter's
    packages but not the editable install, and run ``bulletrov run demo`` from an empty folder."""
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "-q"]
    subprocess.run([*pip, "wheel", str(ROOT), "-w", str(tmp_path / "wheel"), "--no-deps"], check=True,
                   capture_output=True, timeout=300)
    wheel = next((tmp_path / "wheel").glob("bulletrov-*.whl"))
    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=False)
    py = env_dir / "bin" / "python"
    site = Path(subprocess.run([py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               check=True, capture_output=True, text=True).stdout.strip())
    # This interpreter's packages as plain path entries: their .pth files (the editable install's
    # import hook among them) are not run, so only the wheel provides bulletrov.
    ours = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    (site / "deps.pth").write_text("\n".join(sorted(ours)) + "\n")
    subprocess.run([*pip, "--python", str(py), "install", "--no-deps", str(wheel)], check=True,
                   capture_output=True, timeout=300)
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    where = subprocess.run([py, "-c", "import bulletrov; print(bulletrov.__file__)"], cwd=work, env=env,
                           check=True, capture_output=True, text=True).stdout.strip()
    assert Path(where).is_relative_to(site), where
    exe = env_dir / "bin" / "bulletrov"
    r = subprocess.run([exe, "run", "demo", "--out", "o", "--set", "simulation.duration=2", "--no-plots",
                        "--no-progress"], cwd=work, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert (work / "o" / "timeseries.csv").is_file() and (work / "o" / "summary.json").is_file()


# --------------------------------------------------------------------------------------------------
# Input files refused by kind and size before they are read (issue 19)

def _not_a_file(kind: str, tmp_path: Path) -> Path:
    """A scenario argument that is no regular file: a folder, a FIFO, a device, a loop of links."""
    if kind == "a folder":
        (tmp_path / "s.yaml").mkdir()
        return tmp_path / "s.yaml"
    if kind == "a folder without suffix":
        (tmp_path / "s").mkdir()
        return tmp_path / "s"
    if kind == "a named pipe":
        os.mkfifo(tmp_path / "s.yaml")  # opened for reading, it would wait for a writer forever
        return tmp_path / "s.yaml"
    if kind == "a character device":
        return Path("/dev/zero")  # read, it never ends
    (tmp_path / "a.yaml").symlink_to(tmp_path / "b.yaml")
    (tmp_path / "b.yaml").symlink_to(tmp_path / "a.yaml")
    return tmp_path / "a.yaml"


NOT_A_FILE = {"a folder": "a folder, not a scenario file", "a folder without suffix": "a folder, not a scenario file",
              "a named pipe": "a named pipe (FIFO), not a scenario file",
              "a character device": "a character device, not a scenario file",
              "a loop of symbolic links": "cannot read: a loop of symbolic links"}


@pytest.mark.parametrize("kind", list(NOT_A_FILE))
def test_a_scenario_that_is_not_a_regular_file_is_refused_unread(kind, tmp_path):
    path = _not_a_file(kind, tmp_path)
    out = tmp_path / "out"
    line = assert_bad_input(bulletrov("run", str(path), "--out", str(out), cwd=tmp_path), out)
    assert line == f"bulletrov: {path}: {NOT_A_FILE[kind]}"
    with pytest.raises(ConfigError, match=re.escape(NOT_A_FILE[kind])):
        load_scenario(path)


def test_an_oversized_file_is_refused_by_its_size_unread(tmp_path):
    """A sparse file of a terabyte (no disk space): read, it would take hours; refused by its stat."""
    f = tmp_path / "huge.yaml"
    with open(f, "wb") as h:
        h.truncate(1 << 40)
    with pytest.raises(ConfigError) as e:
        read_mapping(f, "scenario file")
    assert str(e.value) == f"{f}: 1.02e+03 GB is larger than the limit of 1 MB for scenario files"
    out = tmp_path / "out"
    line = assert_bad_input(bulletrov("run", str(f), "--out", str(out), cwd=tmp_path), out)
    assert "larger than the limit of 1 MB for scenario files" in line


def test_a_file_read_beyond_its_limit_is_refused():
    """A file that grows between its stat and its read is read no further than the limit."""
    from io import BytesIO

    from bulletrov.input_files import read_limited

    assert read_limited(BytesIO(b"x" * 10), Path("f"), 10) == b"x" * 10
    with pytest.raises(ConfigError, match="f: larger than the limit of 10 bytes"):
        read_limited(BytesIO(b"x" * 11), Path("f"), 10)


def test_a_vehicle_or_world_that_is_a_folder_says_so(tmp_path):
    (tmp_path / "v.yaml").mkdir()
    (tmp_path / "w.yaml").mkdir()
    with pytest.raises(ConfigError, match=r"v\.yaml: a folder, not a vehicle file"):
        load_scenario_dict({"vehicle": "v.yaml"}, tmp_path / "s.yaml")
    with pytest.raises(ConfigError, match=r"w\.yaml: a folder, not a world file"):
        load_scenario_dict({"world": "w.yaml"}, tmp_path / "s.yaml")


def test_text_that_is_not_utf8_names_the_byte(tmp_path):
    (tmp_path / "s.yaml").write_bytes(b"vehicle: minerva\nname: \xff\n")
    with pytest.raises(ConfigError, match=r"not UTF-8 text \(byte 0xff at offset 23\)"):
        load_scenario(tmp_path / "s.yaml")


def test_the_scenario_is_parsed_once(tmp_path):
    """The kernel choice reads the file before the loader: the loader gets that same document (or its
    error) instead of parsing the text again; a file that changed is parsed anew."""
    from bulletrov.run_size import run_size

    f = tmp_path / "s.yaml"
    f.write_text("simulation: {duration: 2}\n")
    assert run_size(f, ["simulation.duration=1"]).steps == 100
    first = read_mapping(f)
    assert first == {"simulation": {"duration": 2}}  # the overrides did not touch the document
    assert read_mapping(f) is first
    assert load_scenario(f).config.simulation.duration == 2
    f.write_text("simulation: {duration: 3}\n")  # changed, the same size
    assert read_mapping(f) == {"simulation": {"duration": 3}}
    f.write_text("a: [1\n")
    assert run_size(f, []) is None
    with pytest.raises(ConfigError, match=f"{re.escape(str(f))}: YAML syntax error"):
        read_mapping(f)
    g = tmp_path / "same_text.yaml"
    g.write_text("a: [1\n")
    with pytest.raises(ConfigError, match=f"{re.escape(str(g))}: YAML syntax error"):  # named after its own file
        read_mapping(g)


def _png_header(width: int, height: int) -> bytes:
    """A PNG whose header says ``width`` x ``height`` 8-bit grey pixels (its data is not all there)."""
    import struct
    import zlib

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(b"\0" * 100)) + chunk(b"IEND", b""))


def _npy_header(shape: tuple[int, ...], dtype: str = "<f8") -> bytes:
    import io

    import numpy as np

    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": dtype, "fortran_order": False, "shape": shape})
    return buf.getvalue()


HUGE_IMAGES = {
    # 12000 x 12000 (140 KB as a real PNG, 74 bytes here): decoded, it grew past 7.5 GB; Pillow warned
    "heightmap PNG": ("heightmap", "huge.png", _png_header(12000, 12000),
                      "seabed.heightmap: heightmap huge.png: 12000 x 12000 pixels, more than the limit of 1025 x 1025"),
    "heightmap .npy": ("heightmap", "huge.npy", _npy_header((100_000, 100_000)),
                       "seabed.heightmap: heightmap huge.npy: 100000 x 100000 pixels, more than the limit of "
                       "1025 x 1025"),
    "heightmap .npy of objects": ("heightmap", "obj.npy", _npy_header((4, 4), "|O"),
                                  "seabed.heightmap: heightmap obj.npy: holds object values, not numbers"),
    "heightmap FIFO": ("heightmap", "pipe.png", None, "seabed.heightmap: heightmap pipe.png: a named pipe (FIFO), "
                                                      "not a heightmap"),
    "texture PNG": ("texture", "tex.png", _png_header(5000, 5000),
                    "seabed.texture: texture tex.png: 5000 x 5000 pixels, more than the limit of 4096 x 4096"),
}


@pytest.mark.parametrize("case", list(HUGE_IMAGES))
def test_a_huge_image_is_refused_from_its_header(case, tmp_path):
    key, name, data, expected = HUGE_IMAGES[case]
    if data is None:
        os.mkfifo(tmp_path / name)
    else:
        (tmp_path / name).write_bytes(data)
    seabed = ("{type: heightmap, heightmap: %s, resolution: 1.0}" % name if key == "heightmap"
              else "{type: flat, depth: 20, texture: %s}" % name)
    (tmp_path / "w.yaml").write_text(f"name: w\nseabed: {seabed}\n")
    (tmp_path / "s.yaml").write_text("world: w.yaml\nsimulation: {duration: 1}\n")
    out = tmp_path / "out"
    line = assert_bad_input(bulletrov("run", "s.yaml", "--out", str(out), cwd=tmp_path), out)  # no Pillow warning
    assert line == f"bulletrov: {tmp_path / 'w.yaml'}: {expected}"


# --------------------------------------------------------------------------------------------------
# A sweep of a million runs: checked by its shape, planned as it runs (issue 19)

def test_a_million_run_grid_is_planned_as_it_runs_and_checked_by_its_shape():
    import itertools

    from bulletrov.batch.design import Design, iter_plan, parse_vary

    axis = "[" + ", ".join(str(i) for i in range(1000)) + "]"
    design = Design((parse_vary(f"initial.position_ned.0={axis}"), parse_vary(f"initial.position_ned.1={axis[:-1]}"
                                                                               .rsplit(",", 500)[0] + "]")), (0, 7))
    assert design.size == 1_000_000
    first = list(itertools.islice(iter_plan(design), 3))
    assert [r.overrides for r in first] == [
        ("initial.position_ned.0=0", "initial.position_ned.1=0", "simulation.seed=0"),
        ("initial.position_ned.0=0", "initial.position_ned.1=0", "simulation.seed=7"),
        ("initial.position_ned.0=0", "initial.position_ned.1=1", "simulation.seed=0")]
    reps = design.representatives(200)
    assert len(reps) <= 200
    for key, last in (("initial.position_ned.0", 999), ("initial.position_ned.1", 499)):  # first and last values
        assert {0, last} <= {values[key] for values, _ in reps}
    assert {seed for _, seed in reps} == {0, 7}


def test_a_bad_value_of_a_long_axis_is_refused_before_anything_is_written(tmp_path):
    axis = "[" + ", ".join(str(i * 0.01) for i in range(1000)) + "]"
    out = tmp_path / "out"
    r = bulletrov("batch", "dp_current", "--vary", "simulation.dt=[0.01, -1]", "--vary",
                  f"initial.position_ned.0={axis}", "--out", str(out), "--no-progress", cwd=tmp_path)
    assert "simulation.dt: must be positive, got -1" in assert_bad_input(r, out)


@pytest.mark.slow
def test_a_million_run_sweep_starts_its_first_run_and_stops_on_sigterm(tmp_path):
    """The old sweep checked all 1 000 000 runs first (50 minutes); this one starts at once. Waits for
    the first row of batch.csv (bounded generously), then ends the sweep with SIGTERM."""
    import signal
    import time

    axis = "[" + ", ".join(str(i * 0.001) for i in range(1000)) + "]"
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "bulletrov", "batch", "demo", "--vary",
                             f"initial.position_ned.0={axis}", "--vary", f"initial.position_ned.1={axis}",
                             "--set", "simulation.duration=0.1", "--jobs", "1", "--no-plots", "--no-progress",
                             "--out", str(out)], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        deadline = time.monotonic() + 600  # a bound, not a measurement: the old code needed 50 minutes
        while time.monotonic() < deadline and proc.poll() is None:
            csv_file = out / "batch.csv"
            if csv_file.is_file() and len(csv_file.read_text().splitlines()) >= 2:
                break
            time.sleep(0.5)
        assert proc.poll() is None, proc.communicate()[1]
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 143, err
    assert "of 1000000 runs finished" in err.splitlines()[-1]


# --------------------------------------------------------------------------------------------------
# The smaller defects of issue 19: each one line, exit 2, nothing written

SEED_2_70 = str(2**70)
SMALL_DEFECTS = {
    # a name longer than the file system allows: was an OSError traceback
    "--out of 300 characters": (["run", "demo", "--out", "a" * 300], {}, "--out: the name 'aaaa"),
    # was a ValueError traceback from rosgraph; checked before ROS is even imported
    "ROS_MASTER_URI malformed": (["ros", "demo"], {"ROS_MASTER_URI": "http://foo:bar"},
                                 "environment: ROS_MASTER_URI: expected http://HOST:PORT with a port number"),
    "ROS_MASTER_URI without a scheme": (["ros", "demo"], {"ROS_MASTER_URI": "localhost:11311"}, "ROS_MASTER_URI"),
    # was: "no such scenario key (from an override)" with no key at all
    "--set =5": (["run", "demo", "--set", "=5"], {}, "command line: --set: expected KEY=VALUE with a scenario key"),
    # was accepted
    "inertia breaking the triangle inequality": (
        ["run", "demo", "--set", "vehicle={base: bluerov2_heavy, inertia_co: [[10, 0, 0], [0, 10, 0], [0, 0, 500]]}"],
        {}, "vehicle.inertia_co: is not a physical inertia: the principal moments about the COG (10, 10, 500 kg m^2) "
            "break the triangle inequality"),
    # was: "Input should be less than or equal to 4096"
    "a camera too wide": (["run", "demo", "--set", "sensors=[{type: camera, width: 5000}]"], {},
                          "sensors.0.width: must be at most 4096, got 5000"),
    "a rate as text": (["run", "demo", "--set", "output.plots=maybe"], {}, "output.plots: expected true or false, "
                                                                             "got 'maybe'"),
    # run and batch take one rule: 0 <= seed < 2^63
    "run: a negative seed": (["run", "demo", "--set", "simulation.seed=-1"], {},
                             "simulation.seed: a seed is a whole number from 0 to 2^63 - 1"),
    "run: a seed of 2^70": (["run", "demo", "--set", f"simulation.seed={SEED_2_70}"], {},
                            "simulation.seed: a seed is a whole number from 0 to 2^63 - 1"),
    "batch: a seed of 2^70": (["batch", "demo", "--seeds", SEED_2_70], {},
                              "--seeds: a seed is a whole number from 0 to 2^63 - 1"),
    # was accepted: rov2 chased its own station
    "follow its own vehicle": (["run", "leader_follower", "--set", "vehicles.1.control.modules.0.leader=rov2"], {},
                               "vehicles.1.control.modules.0.leader: follow on rov2 would follow rov2 itself"),
    "follow its own truth": (["run", "leader_follower", "--set",
                              "vehicles.1.control.modules.0.inputs={leader: nav/truth}"], {},
                             "vehicles.1.control.modules.0.inputs.leader: follow on rov2 would follow rov2 itself"),
    # was: gigabytes written without a word
    "dt of a nanosecond": (["run", "demo", "--set", "simulation.dt=1e-9", "--set", "simulation.duration=0.5"], {},
                           "simulation.dt: 1e-09 s is below the smallest physics step of 1e-05 s"),
    "more rows than sane": (["run", "demo", "--set", "simulation.dt=1e-4", "--set", "simulation.duration=2000"], {},
                            "output.rate: 2e+07 rows of output (2000 s at every physics step of 0.0001 s), more than "
                            "the limit of 10,000,000"),
}


@pytest.mark.parametrize("case", list(SMALL_DEFECTS))
def test_a_small_defect_of_issue_19_is_one_line(case, tmp_path):
    args, env, expected = SMALL_DEFECTS[case]
    out = tmp_path / "out"
    if "--out" not in args:
        args = [*args, "--out", str(out)]
    r = subprocess.run([sys.executable, "-m", "bulletrov", *args, "--no-progress"], cwd=tmp_path,
                       env={**os.environ, **env}, capture_output=True, text=True, timeout=300)
    line = assert_bad_input(r, out)
    assert expected in line, line
    assert not any(tmp_path.iterdir())  # the working folder: no runs/, no --out


def test_a_rock_seed_follows_the_seed_rule(tmp_path):
    (tmp_path / "w.yaml").write_text("name: w\nrocks: {count: 3, seed: -2, area_ne: [[0, 0], [5, 5]]}\n")
    with pytest.raises(ConfigError, match="rocks.seed: a seed is a whole number from 0 to 2"):
        load_scenario_dict({"world": "w.yaml"}, tmp_path / "s.yaml")


def test_a_flat_plate_meets_the_triangle_inequality_exactly():
    """Iz = Ix + Iy for a plate: a real body, accepted."""
    s = load_scenario_dict({"vehicle": {"base": "bluerov2_heavy",
                                        "inertia_co": [[0.3, 0, 0], [0, 0.2, 0], [0, 0, 0.5]]}})
    assert s.vehicle.inertia_co[2][2] == 0.5


@pytest.mark.parametrize("factor, text", [(0.49, "0.49x"), (0.0049, "0.0049x"), (4.25, "4.2x"), (9.96, "10x"),
                                          (312.4, "312x"), (None, "infx")])
def test_real_time_factors_keep_their_significant_digits(factor, text):
    from bulletrov.cli_common import end_line, speed_text
    from bulletrov.observer import RunEnd

    assert speed_text(factor) == text
    if factor is not None:
        end = RunEnd("ok", 49, 0.49, 0.49 / factor)
        assert f"({text} real time)" in end_line("bullet", end, Path("o"))


def test_a_folder_named_like_a_shipped_scenario_does_not_hide_it(tmp_path, monkeypatch):
    """``bulletrov run demo --out demo`` twice: the second finds the shipped demo, not the folder."""
    (tmp_path / "demo").mkdir()
    monkeypatch.chdir(tmp_path)
    assert load_scenario("demo").file == data_dir("scenarios") / "demo.yaml"
