"""Worlds: seabed queries, Bullet terrain, collisions and contacts, user heightmaps and obstacles."""

import math

import numpy as np
import pytest
import yaml

from bulletrov.cli import main
from bulletrov.config import load_scenario, load_scenario_dict
from bulletrov.frames import quat_to_rotation
from bulletrov.simulation import Simulation
from bulletrov.urdf_geometry import collision_box_corners
from bulletrov.world.seabed import Seabed
from conftest import scenario, stderr_lines


def lowest_point_depth(sim, corners):
    """Deepest point of the vehicle's collision boxes, NED down [m]."""
    x = sim.engine.state_enu()
    pts = x[0:3] + (quat_to_rotation(np.ascontiguousarray(x[3:7])) @ corners.T).T
    return float(-pts[:, 2].min())


def test_default_seabed_is_a_terrain_with_ridge_rocks_and_pipeline():
    s = load_scenario_dict({"world": "seabed"})
    sb = Seabed.from_config(s.world.seabed)
    (n0, e0), (n1, e1) = sb.bounds_ne
    assert n1 - n0 >= 200 and e1 - e0 >= 200
    n, e = np.meshgrid(np.linspace(n0, n1, 60), np.linspace(e0, e1, 60))
    d = sb.depth_at(n, e)
    assert 15.0 <= d.min() < 17.0 and 28.0 < d.max() <= 30.0
    slope = np.degrees(np.arctan(np.max(np.abs(np.gradient(d, (n1 - n0) / 59)))))
    assert slope > 10  # real slopes (the ridge flanks)
    with Simulation(s, engine="bullet") as sim:
        names = set(sim.engine.world_bodies.values())
        assert {"seabed", "pipeline"} <= names and sum(nm.startswith("rock_") for nm in names) >= 30
        # the Bullet terrain is the same function: ray casts down meet depth_at
        for nn, ee in [(0.0, 0.0), (37.3, -55.1), (-90.0, 101.0)]:
            r = sim.engine.raycast_ned(np.array([[nn, ee, 0.0]]), np.array([[0.0, 0.0, 1.0]]), 60.0)[0]
            assert abs(r - float(sb.depth_at(nn, ee))) < 0.05 or r < float(sb.depth_at(nn, ee))  # rocks may be on top


def test_seabed_raycast_matches_bullet():
    s = load_scenario_dict({"world": "seabed"})
    sb = Seabed.from_config(s.world.seabed)
    with Simulation(s, engine="bullet") as sim:
        o = np.array([[10.0, -20.0, 5.0]])
        d = np.array([[0.5, 0.3, 0.8]]) / np.linalg.norm([0.5, 0.3, 0.8])
        rb = sim.engine.raycast_ned(o, d, 100.0)[0]
        ra = sb.raycast(o[0], d[0], 100.0)
        assert abs(rb - ra) < 0.1


def test_driving_into_the_seabed_at_1_5_m_s_does_not_tunnel(tmp_path):
    """1.5 m/s straight down onto flat_seabed (20 m): stops at the bottom, contacts logged, no NaN."""
    s = scenario(world="flat_seabed", initial={"position_ned": [0, 0, 15], "velocity_body": [0, 0, 1.5, 0, 0, 0]},
                 inputs={"wrench_body": [0, 0, 254 * 1.5 + 635 * 2.25 + 5, 0, 0, 0]},  # holds 1.5 m/s in water
                 simulation={"duration": 10})
    corners = collision_box_corners(s.vehicle.urdf)
    deepest = 0.0
    with Simulation(s, engine="bullet") as sim:
        speed_at_impact = None
        for _ in range(1000):
            w_before = sim.engine.state_ned()[9]
            sim.engine.step(np.zeros(5), np.array([0, 0, 254 * 1.5 + 635 * 2.25 + 5, 0, 0, 0.0]))
            deepest = max(deepest, lowest_point_depth(sim, corners))
            if speed_at_impact is None and sim.engine.contacts:
                speed_at_impact = w_before
        x = sim.engine.state_ned()
        assert np.all(np.isfinite(x))
        assert speed_at_impact is not None and speed_at_impact > 1.4
        assert deepest < 20.0 + 0.01
        assert abs(x[9]) < 1e-3  # at rest on the bottom
        assert len(sim.engine.contacts) > 0
    out = tmp_path / "o"
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump({"world": "flat_seabed", "initial": {"position_ned": [0, 0, 17]},
                                    "inputs": {"wrench_body": [0, 0, 1815, 0, 0, 0]},
                                    "simulation": {"duration": 5}}))
    assert main(["run", str(path), "--out", str(out), "--no-plots", "--no-progress"]) == 0
    rows = (out / "contacts.csv").read_text().splitlines()
    assert rows[0] == "t,other_body,north,east,down,normal_force" and len(rows) > 10
    assert all(r.split(",")[1] == "seabed" for r in rows[1:])
    assert all(abs(float(r.split(",")[4]) - 20.0) < 0.02 for r in rows[1:])
    import json

    summary = json.loads((out / "summary.json").read_text())
    assert summary["contacts"]["points"] == len(rows) - 1 and summary["contacts"]["bodies"] == ["seabed"]


def test_negatively_buoyant_vehicle_settles_without_jitter():
    s = scenario(world="flat_seabed", vehicle={"base": "minerva", "buoyancy": 460 * 9.81 - 50.0},
                 initial={"position_ned": [0, 0, 18]}, simulation={"duration": 60})
    with Simulation(s, engine="bullet") as sim:
        r = sim.run()
        speed = np.linalg.norm(r.data[:, 7:10], axis=1)
        assert np.max(speed[-2000:]) < 1e-3  # below 1 mm/s after settling
        assert np.max(np.abs(r.data[-2000:, 10:13])) < 1e-3
        # resting on the skids: CO 0.40 m above the bottom
        assert abs(r.data[-1, 2] - (20.0 - 0.40)) < 0.005
        # the seabed carries the net weight (contacts accelerate the added mass too)
        last_t = r.contacts[-1][0]
        fn = sum(c[5] for c in r.contacts if c[0] == last_t)
        assert abs(fn - 50.0) < 0.5


def test_user_heightmap_npy_and_obstacles(tmp_path):
    depths = np.full((21, 31), 25.0)
    depths[:, 15:] = 22.0  # a 3 m step in the east half
    np.save(tmp_path / "step.npy", depths)
    (tmp_path / "w.yaml").write_text(yaml.safe_dump({
        "name": "test_world",
        "seabed": {"type": "heightmap", "heightmap": "step.npy", "resolution": 1.0, "center_ne": [0, 0]},
        "obstacles": [{"type": "box", "name": "crate", "position_ned": [0, -8, 0], "size": [2, 2, 2],
                       "on_seabed": True},
                      {"type": "cylinder", "position_ned": [5, -5, 24], "radius": 0.5, "length": 4}],
    }))
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({"world": "w.yaml", "simulation": {"duration": 1}}))
    s = load_scenario(tmp_path / "s.yaml")
    sb = Seabed.from_config(s.world.seabed)
    assert float(sb.depth_at(0, -10)) == 25.0 and float(sb.depth_at(0, 10)) == 22.0
    assert math.isinf(float(sb.depth_at(50, 0)))  # off the map
    with Simulation(s, engine="bullet") as sim:
        names = sim.engine.world_bodies
        assert "crate" in names.values() and "cylinder_1" in names.values()
        down = np.array([[0.0, 0.0, 1.0]])
        top_of_crate = sim.engine.raycast_ned(np.array([[0.0, -8.0, 10.0]]), down, 50.0)[0] + 10.0
        assert abs(top_of_crate - 23.0) < 0.01  # 2 m crate resting on the 25 m bottom
        east_half = sim.engine.raycast_ned(np.array([[0.0, 10.0, 10.0]]), down, 50.0)[0] + 10.0
        assert abs(east_half - 22.0) < 0.01


@pytest.mark.parametrize("case,where,what", [
    ("sensor_type", "sensors.0.type", "unknown sensor type"),
    ("negative_rate", "sensors.0.rate", "positive"),
    ("missing_heightmap", "seabed.heightmap", "not found"),
    ("unreadable_heightmap", "seabed.heightmap", "cannot read"),
])
def test_world_and_sensor_bad_input(tmp_path, capsys, case, where, what):
    (tmp_path / "junk.png").write_bytes(b"this is not a png")
    world = {"name": "w", "seabed": {"type": "heightmap", "heightmap": "nothere.png", "resolution": 1.0}}
    sc = {"simulation": {"duration": 1}}
    if case == "sensor_type":
        sc["sensors"] = [{"type": "lidar", "rate": 5}]
    elif case == "negative_rate":
        sc["sensors"] = [{"type": "dvl", "rate": -5}]
    else:
        if case == "unreadable_heightmap":
            world["seabed"]["heightmap"] = "junk.png"
        (tmp_path / "w.yaml").write_text(yaml.safe_dump(world))
        sc["world"] = "w.yaml"
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(sc))
    out = tmp_path / "out"
    assert main(["run", str(tmp_path / "s.yaml"), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(stderr_lines(err)) == 1 and where in err and what in err, err
    assert ("w.yaml" in err) if "heightmap" in case else ("s.yaml" in err)
    assert not out.exists()


def test_mesh_obstacle(tmp_path):
    """A Wavefront mesh (a 2 m cube) as an obstacle: rays hit its top face."""
    v = [(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]
    faces = [(1, 3, 4, 2), (5, 6, 8, 7), (1, 2, 6, 5), (3, 7, 8, 4), (1, 5, 7, 3), (2, 4, 8, 6)]
    (tmp_path / "cube.obj").write_text("".join(f"v {a} {b} {c}\n" for a, b, c in v)
                                       + "".join("f " + " ".join(map(str, f)) + "\n" for f in faces))
    (tmp_path / "w.yaml").write_text(yaml.safe_dump({
        "name": "mesh_world", "seabed": {"type": "flat", "depth": 30.0},
        "obstacles": [{"type": "mesh", "name": "cube", "file": "cube.obj", "position_ned": [0, 0, 10]}]}))
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({"world": "w.yaml", "simulation": {"duration": 1},
                                                     "initial": {"position_ned": [20, 0, 5]}}))
    with Simulation(load_scenario(tmp_path / "s.yaml"), engine="bullet") as sim:
        r = sim.engine.raycast_ned(np.array([[0.0, 0.0, 0.0]]), np.array([[0.0, 0.0, 1.0]]), 50.0)[0]
        assert abs(r - 9.0) < 0.05  # top of the cube at 9 m (centre 10 m, +-1 m)
        assert "cube" in sim.engine.world_bodies.values()
