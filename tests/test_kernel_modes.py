"""Kernels compiled or interpreted: the same bits either way, and ``bulletrov run`` of a short run
interprets them (no numba to load)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from bulletrov.config.scenario import SimulationConfig
from bulletrov.frames import wrap_angle, wrap_angles
from bulletrov.recording.topics import read_topics
from bulletrov.run_size import DEFAULT_DT, DEFAULT_DURATION, INTERPRETED_MAX_STEPS, run_size
from bulletrov.smallmat import _matmul_numpy, _matvec_numpy, matmul, matvec, solve

WALL_CLOCK = ("wall_time", "real_time_factor", "steps_per_second", "kernels", "compile_time")


def bits(a: np.ndarray) -> bytes:
    return np.ascontiguousarray(a, dtype=np.float64).tobytes()


@pytest.mark.parametrize("n,k,m", [(14, 14, 14), (3, 14, 14), (14, 3, 14), (1, 14, 1), (14, 1, 14), (2, 5, 3)])
def test_small_matrix_products_have_the_same_bits_compiled_and_interpreted(rng, n, k, m):
    a, b, v = rng.normal(size=(n, k)), rng.normal(size=(k, m)), rng.normal(size=k)
    assert bits(matmul(a, b)) == bits(_matmul_numpy(a, b))
    assert bits(matmul(b.T, a.T)) == bits(_matmul_numpy(b.T, a.T))  # strided views
    assert bits(matvec(a, v)) == bits(_matvec_numpy(a, v))
    np.testing.assert_allclose(matmul(a, b), a @ b, rtol=0, atol=1e-13 * k)
    np.testing.assert_allclose(matvec(a, v), a @ v, rtol=0, atol=1e-13 * k)


@pytest.mark.parametrize("n", [1, 2, 3, 6])
def test_solve_matches_lapack_and_itself_interpreted(rng, n):
    q = rng.normal(size=(n, n))
    s = q @ q.T + 0.1 * np.eye(n)  # an innovation covariance
    b = rng.normal(size=(n, 14))
    x = solve(s, b)
    np.testing.assert_allclose(x, np.linalg.solve(s, b), rtol=1e-10, atol=1e-12)
    assert bits(x) == bits(solve.py_func(s, b) if hasattr(solve, "py_func") else x)
    # a pivot is needed: a zero on the diagonal
    p = np.array([[0.0, 2.0], [3.0, 1.0]])
    np.testing.assert_allclose(solve(p, np.eye(2)), np.linalg.inv(p), rtol=1e-14)


def test_angle_wrap_is_exact_and_one_function(rng):
    a = np.concatenate([rng.normal(scale=30.0, size=2000), [np.pi, -np.pi, 0.0, 3 * np.pi, -3 * np.pi, 1e-300]])
    w = wrap_angles(a)
    assert bits(w) == bits(np.array([wrap_angle(float(x)) for x in a]))
    assert np.all(w > -np.pi) and np.all(w <= np.pi)
    assert wrap_angle(np.pi) == np.pi and wrap_angle(-np.pi) == np.pi
    k = np.round((a - w) / (2 * np.pi))
    np.testing.assert_allclose(a - 2 * np.pi * k, w, atol=1e-12)  # differs by whole turns only


def test_run_size_reads_what_the_loader_would():
    assert (DEFAULT_DT, DEFAULT_DURATION) == (SimulationConfig().dt, SimulationConfig().duration)
    s = run_size("demo", ["simulation.duration=1"])
    assert (s.steps, s.vehicles, s.imaging, s.short) == (100, 1, False, True)
    s = run_size("demo", [f"simulation.duration={INTERPRETED_MAX_STEPS * 0.01 * 2:g}"])
    assert s.steps == 2 * INTERPRETED_MAX_STEPS and not s.short
    s = run_size("two_rovs_collide", ["simulation.duration=4", "simulation.dt=0.02"])
    assert (s.steps, s.vehicles) == (200, 2)
    assert run_size("seabed_camera", ["simulation.duration=0.1"]).imaging
    assert run_size("demo", ["sensors=[{type: sonar}]", "simulation.duration=0.1"]).imaging
    assert run_size("/no/such/file.yaml", []) is None
    assert run_size("demo", ["simulation.duration=[1, 2]"]) is None  # for the loader to refuse


def without_wall_clock(obj):
    if isinstance(obj, dict):
        return {k: without_wall_clock(v) for k, v in obj.items() if k not in WALL_CLOCK}
    return obj


def files_of(folder: Path) -> dict[str, bytes]:
    out = {}
    for f in sorted(folder.rglob("*")):
        if f.is_file() and not f.name.startswith(".") and not (f.suffix == ".png" and f.parent == folder):
            data = f.read_bytes()
            if f.name == "summary.json":
                data = json.dumps(without_wall_clock(json.loads(data)), sort_keys=True).encode()
            out[str(f.relative_to(folder))] = data
    return out


def run_cli(out: Path, mode: str, *args: str) -> dict:
    env = {**os.environ, "BULLETROV_JIT": mode}
    env.pop("BULLETROV_NO_JIT", None)
    p = subprocess.run([sys.executable, "-m", "bulletrov", "run", *args, "--out", str(out), "--no-progress",
                        "--no-plots"], capture_output=True, text=True, env=env, timeout=600)
    assert p.returncode == 0, p.stderr
    return json.loads((out / "summary.json").read_text())


SEABED = {"world": "flat_seabed", "initial": {"position_ned": [0, 0, 18.5]},
          "simulation": {"duration": 2}, "inputs": {"wrench_body": [0, 0, 300, 0, 0, 5]},
          "sensors": [{"type": "dvl", "rate": 5}, {"type": "depth", "rate": 10}, {"type": "imu", "rate": 50}]}


def in_mode(mode: str, code: str) -> str:
    """What ``code`` prints in a fresh process whose kernels are compiled (``1``) or interpreted (``0``)."""
    env = {**os.environ, "BULLETROV_JIT": mode}
    env.pop("BULLETROV_NO_JIT", None)
    return subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True, text=True,
                          timeout=600).stdout


def test_powers_and_the_csv_text_have_the_same_bits_both_ways():
    """Integer powers (numba squares repeatedly, Python calls pow) and the CSV writer's decimal scaling
    outside 1e-13..1e32, on values chosen to round differently when the two disagree."""
    code = ("import numpy as np\n"
            "from bulletrov.recording.csvfast import format_block\n"
            "from bulletrov.thrusters import _directed_thrust\n"
            "c = np.array([0.5, -0.3, 0.1, -0.02])\n"
            "print(repr(float(_directed_thrust(10.0, 1.0, c, 0.3, 0.2, 1.0, 1025.0))))\n"
            "print(repr(float(_directed_thrust(7.3, -1.0, c, 0.1, 0.12, 0.9, 1025.0))))\n"
            "x = np.array([[5.6063946214999995e-25, 1.2345678905e-17, 9.8765432105e+40, -3.3333333335e-200]])\n"
            "print(format_block(x).decode())\n")
    assert in_mode("0", code) == in_mode("1", code)


@pytest.mark.parametrize("case", ["lawnmower_ekf", "seabed", "two_rovs_collide", "bluerov2_depth_heading_hold",
                                  "reference", "thruster_diameter", "camera_and_sonar"])
def test_interpreted_and_compiled_runs_write_the_same_bytes(tmp_path, case):
    """Every output file, to the last digit: the EKF (matrix products, solves, angle wraps), contacts and
    noisy sensors, two vehicles in one world, the command-model thrusters with ArduSub's pilot, and the
    reference engine."""
    if case == "seabed":
        (tmp_path / "s.yaml").write_text(yaml.safe_dump(SEABED))
        args = [str(tmp_path / "s.yaml")]
    elif case == "thruster_diameter":  # d^4 of a diameter whose powers round differently by method
        (tmp_path / "s.yaml").write_text(yaml.safe_dump({
            "vehicle": {"base": "minerva", "thrusters": {"diameter": 0.2}}, "simulation": {"duration": 3},
            "inputs": {"rpm": [0, 0, 0, 700, 1000]}}))
        args = [str(tmp_path / "s.yaml")]
    elif case == "camera_and_sonar":  # float32 images into the per-pixel kernels
        args = ["seabed_camera", "--set", "simulation.duration=0.2", "--set",
                "sensors=[{type: camera, rate: 10}, {type: sonar, rate: 10, range_bins: 128, beams: 64, npy: true}]"]
    elif case == "reference":
        args = ["dp_current", "--engine", "reference", "--set", "simulation.duration=2"]
    else:
        args = [case, "--set", f"simulation.duration={4 if case == 'two_rovs_collide' else 3}"]
    if case == "lawnmower_ekf":
        args += ["--topics"]  # the bus too: every estimate message
    a = run_cli(tmp_path / "interpreted", "0", *args)
    b = run_cli(tmp_path / "compiled", "1", *args)
    assert (a["kernels"], b["kernels"]) == ("interpreted", "compiled")
    fa, fb = files_of(tmp_path / "interpreted"), files_of(tmp_path / "compiled")
    assert fa.keys() == fb.keys()
    differ = [f for f in fa if fa[f] != fb[f] and f != "topics.mcap"]
    assert not differ, differ
    if "topics.mcap" in fa:  # its chunks close by the wall clock: the messages, with their JSON text
        ma, mb = (read_topics(d / "topics.mcap") for d in (tmp_path / "interpreted", tmp_path / "compiled"))
        assert ma.keys() == mb.keys() and "nav/estimate" in ma
        assert ma == mb
    if case == "two_rovs_collide":
        assert any("contacts.csv" in f for f in fa)


def test_a_short_run_interprets_a_long_or_imaging_one_compiles(tmp_path):
    assert run_cli(tmp_path / "a", "auto", "demo", "--set", "simulation.duration=1")["kernels"] == "interpreted"
    long = (INTERPRETED_MAX_STEPS + 100) * 0.01
    assert run_cli(tmp_path / "b", "auto", "demo", "--set", f"simulation.duration={long:g}")["kernels"] == "compiled"
    assert run_cli(tmp_path / "c", "auto", "seabed_camera", "--set", "simulation.duration=0.1")["kernels"] == \
        "compiled"
    assert run_cli(tmp_path / "d", "1", "demo", "--set", "simulation.duration=1")["kernels"] == "compiled"


def test_the_command_loads_no_kernel_before_it_has_chosen():
    code = ("import sys, bulletrov.cli\n"
            "bulletrov.cli._parser()\n"  # every command's arguments too (their modules load with the parser)
            "bad = [m for m in sys.modules if m == 'numba' or m in ('bulletrov.frames', 'bulletrov.config')]\n"
            "assert not bad, bad\n")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_old_kernel_caches_are_pruned_to_the_most_recently_used(tmp_path):
    from bulletrov._jit import prune_caches

    names = [f"{i:016x}" for i in range(12)]
    for i, n in enumerate(names):
        (tmp_path / n).mkdir()
        (tmp_path / n / "warm").write_text("x")
        os.utime(tmp_path / n / "warm", (1e9 + i, 1e9 + i))  # used in this order
    (tmp_path / "not-a-cache").mkdir()
    removed = prune_caches(tmp_path, 8)
    assert sorted(p.name for p in removed) == names[:4]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(names[4:] + ["not-a-cache"])


def test_the_command_from_python_leaves_the_process_compiled(tmp_path):
    """``main([...])`` from a script or a notebook runs the command; only the ``bulletrov`` command itself
    decides how the kernels of its whole process run."""
    code = ("from bulletrov.cli import main\n"
            f"main(['run', 'demo', '--out', {str(tmp_path / 'o')!r}, '--no-plots', '--no-progress', "
            "'--set', 'simulation.duration=1'])\n"
            "from bulletrov._jit import kernels_mode\n"
            "print(kernels_mode())\n")
    assert in_mode("auto", code).split()[-1] == "compiled"
