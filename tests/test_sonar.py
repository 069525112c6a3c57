"""Imaging sonar: echoes where geometry puts them, shadows, the seabed's first return, transmission
loss, speckle seeded per sensor, files and bus, configuration errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from bulletrov.cli import main
from bulletrov.sensors.acoustics import transmission_loss_db
from bulletrov.sensors.base import Truth
from bulletrov.simulation import Simulation
from conftest import scenario, stderr_lines

NEUTRAL = {"base": "minerva", "buoyancy": 460 * 9.81, "cob": [0, 0, -0.12]}
BOTTOM = 20.0
DEPTH = 15.0  # of the CO; the sonar is mounted MOUNT_Z below it, level
MOUNT_Z = 0.6


def world_file(tmp_path, obstacles=(), depth=BOTTOM):
    path = tmp_path / "w.yaml"
    path.write_text(yaml.safe_dump({"name": "w", "seabed": {"type": "flat", "depth": depth, "extent": 400.0},
                                    "obstacles": list(obstacles)}))
    return str(path)


def ping(world, depth=DEPTH, seed=0, renderer="auto", **sonar):
    """(intensity (bins, beams), sensor) of one ping of a level sonar at (0, 0) looking north."""
    s = scenario(world=world, vehicle=NEUTRAL, initial={"position_ned": [0.0, 0.0, depth]},
                 simulation={"duration": 0.01, "seed": seed},
                 sensors=[{"type": "sonar", "name": "fls", "rate": 10, "renderer": renderer,
                           "mount": {"position": [0.0, 0.0, MOUNT_Z], "euler_deg": [0, 0, 0]}, **sonar}])
    with Simulation(s, engine="bullet") as sim:
        son = sim.sensors[0]
        truth = Truth(0.0, sim.engine.sample(np.zeros(5), np.zeros(6)).copy(), 5)
        return son.ping(truth), son


def bin_of(son, r):
    return int((r - son.r_min) / (son.r_max - son.r_min) * son.bins)


def beam_of(son, bearing):
    return int((bearing / son.fov_h + 0.5) * son.n_beams)


def test_a_plate_is_the_strongest_return_where_geometry_puts_it_and_the_seabed_starts_at_the_lower_edge(tmp_path):
    # a narrow upright plate facing the sonar at bearing atan(2 / 8); its nearest point at the sonar's level
    world = world_file(tmp_path, [{"type": "box", "name": "plate", "size": [0.1, 0.12, 3.0],
                                   "position_ned": [8.05, 2.0, DEPTH + MOUNT_Z], "euler_deg": [0, 0, 14.0]}])
    img, son = ping(world, speckle=False)
    assert img.shape == (512, 512)
    face = np.array([8.05, 2.0]) - 0.05 * np.array([math.cos(math.radians(14)), math.sin(math.radians(14))])
    r_plate, bearing = float(np.hypot(*face)), math.atan2(face[1], face[0])
    k, b = np.unravel_index(np.argmax(img), img.shape)
    assert abs(k - bin_of(son, r_plate)) <= 1 and abs(b - beam_of(son, bearing)) <= 1
    # the seabed: nothing before the lower edge of the vertical aperture (10 deg down) meets it
    altitude = BOTTOM - DEPTH - MOUNT_Z
    first = altitude / math.sin(math.radians(10.0))
    beams = [beam_of(son, math.radians(a)) for a in (-40, -20, 0, 40)]
    for beam in beams:
        column = img[:, beam]
        hits = np.nonzero(column > 1e-3 * column.max())[0]
        assert abs(son.ranges[hits[0]] - first) < 0.3, (son.ranges[hits[0]], first)
    assert np.all(img[:bin_of(son, first) - 3][:, beams] == 0.0)


def test_shadow_behind_a_block_is_dark(tmp_path):
    # a block 1.2 m wide, taller than the aperture, 10 m ahead at bearing -20 deg (facing the sonar)
    a = math.radians(-20.0)
    world = world_file(tmp_path, [{"type": "box", "name": "block", "size": [0.5, 1.2, 8.0],
                                   "position_ned": [10.0 * math.cos(a), 10.0 * math.sin(a), BOTTOM - 4.0],
                                   "euler_deg": [0, 0, -20.0]}])
    img, son = ping(world, speckle=False)
    behind = slice(bin_of(son, 27.0), bin_of(son, 39.0))
    shadow = img[behind, beam_of(son, a)].mean()
    lit = np.mean([img[behind, beam_of(son, math.radians(d))].mean() for d in (-40.0, 0.0, 20.0)])
    assert lit > 0 and shadow < 0.05 * lit
    k, b = np.unravel_index(np.argmax(img), img.shape)
    assert abs(son.ranges[k] - 9.75) < 0.2 and abs(son.bearings[b] - a) < math.radians(3.0)


def test_transmission_loss_is_two_way_spreading_and_absorption(tmp_path):
    assert transmission_loss_db(10.0, 0.0) == pytest.approx(40.0)
    assert transmission_loss_db(20.0, 0.25) - transmission_loss_db(10.0, 0.25) == pytest.approx(
        40 * math.log10(2) + 2 * 0.25 * 10)
    # end to end: the total echo of a square plate facing the sonar, at two ranges (seabed out of reach)
    totals = {}
    for r in (6.0, 12.0):
        world = world_file(tmp_path, [{"type": "box", "size": [0.1, 1.0, 1.0],
                                       "position_ned": [r + 0.05, 0.0, 5.0 + MOUNT_Z]}], depth=60.0)
        img, son = ping(world, depth=5.0, speckle=False, fov_deg=[30, 20], beams=256, range=[1, 20],
                        absorption_db_per_m=0.3)
        totals[r] = float(img.sum())
    expected = 10 ** ((transmission_loss_db(12.0, 0.3) - transmission_loss_db(6.0, 0.3)) / 10)
    assert totals[6.0] / totals[12.0] == pytest.approx(expected, rel=0.1)


def test_same_seed_same_image_other_seed_other_speckle(tmp_path):
    world = world_file(tmp_path)
    a, _ = ping(world, seed=4, beams=128, range_bins=128)
    b, _ = ping(world, seed=4, beams=128, range_bins=128)
    c, _ = ping(world, seed=5, beams=128, range_bins=128)
    assert np.array_equal(a, b)
    lit = a > 0
    assert lit.sum() > 1000 and not np.allclose(a[lit], c[lit], rtol=0.1, atol=0.0)
    assert np.array_equal(a > 0, c > 0)  # the same echoes, other speckle
    ratio = a[lit] / np.where(c[lit] > 0, c[lit], 1.0)
    assert np.std(np.log(ratio)) > 0.5  # fully developed speckle: exponential intensity per cell


def test_run_writes_images_index_and_publishes_on_the_bus(tmp_path):
    world = world_file(tmp_path)
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({
        "world": world, "vehicle": NEUTRAL, "initial": {"position_ned": [0, 0, DEPTH]}, "simulation": {"duration": 0.25},
        "sensors": [{"type": "sonar", "name": "fls", "preset": "blueview_p900", "rate": 10, "range_bins": 100,
                     "beams": 64, "noise": {"multiplicative": 0.1, "additive": 1e-6, "range": 0.02}}]}))
    assert main(["run", str(tmp_path / "s.yaml"), "--out", str(tmp_path / "o"), "--no-plots", "--no-progress"]) == 0
    folder = tmp_path / "o/sensors/sonar"
    assert (folder / "fls_000002.png").is_file() and not (folder / "fls_000003.png").exists()
    arr = np.load(folder / "fls_000001.npy")
    assert arr.shape == (100, 64) and arr.dtype == np.float32 and arr.max() > 0
    index = (folder / "fls.csv").read_text().splitlines()
    assert index[0] == "t,frame,png,npy" and index[2] == "0.1,1,fls_000001.png,fls_000001.npy"
    import cv2

    fan = cv2.imread(str(folder / "fls_000000.png"), cv2.IMREAD_GRAYSCALE)
    assert fan.shape[0] == 100 and fan.shape[1] == 2 * math.ceil(100 * math.sin(math.radians(45)))
    s = scenario(world=world, vehicle=NEUTRAL, initial={"position_ned": [0, 0, DEPTH]}, simulation={"duration": 0.25},
                 sensors=[{"type": "sonar", "name": "fls", "rate": 10, "range_bins": 50, "beams": 32}])
    heard = []
    with Simulation(s, engine="bullet") as sim:
        sim.bus.subscribe("sensors/fls", lambda m: heard.append((m.t, m.value)))
        sim.run()
    assert [round(t, 6) for t, _ in heard] == [0.0, 0.1, 0.2]
    t, value = heard[-1][1][0], heard[-1][1][1]
    assert value["intensity"].shape == (50, 32) and value["range"].shape == (50,) and value["bearing"].shape == (32,)
    assert value["bearing"][0] < 0 < value["bearing"][-1] and value["range"][0] < value["range"][-1]


@pytest.mark.parametrize("entry,key", [
    ({"preset": "oculus_m9000"}, "preset"),
    ({"range": [10, 5]}, "range"),
    ({"fov_deg": [200, 20]}, "fov_deg"),
    ({"beams": 1}, "beams"),
])
def test_bad_sonar_configuration_is_one_line_exit_2(tmp_path, capsys, entry, key):
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({"world": "flat_seabed", "simulation": {"duration": 0.1},
                                                     "sensors": [{"type": "sonar", **entry}]}))
    assert main(["run", str(tmp_path / "s.yaml"), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(stderr_lines(err)) == 1 and "s.yaml" in err and f"sensors.0.{key}" in err, err


def test_gym_sensor_observation_carries_the_sonar_image():
    gym = pytest.importorskip("gymnasium")
    import bulletrov.gym  # noqa: F401  (registers the environments)

    sonar = {"type": "sonar", "name": "fls", "rate": 5, "range_bins": 40, "beams": 24}
    env = gym.make("bulletrov/ScenarioEnv-v0", scenario="seabed_camera", observation="sensors",
                   overrides={"sensors": [sonar]})
    try:
        assert env.observation_space["fls"].shape == (40, 24)
        obs, _ = env.reset(seed=0)
        for _ in range(2):
            obs, *_ = env.step(np.zeros(5, np.float32))
        assert obs["fls"].dtype == np.float32 and obs["fls"].shape == (40, 24) and obs["fls"].max() > 0
    finally:
        env.close()
