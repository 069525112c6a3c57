"""The GL rasteriser against geometry and against TinyRenderer: range, segmentation, silhouettes, the
vehicle itself, the fallback without EGL, the depth camera's noise."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest
import yaml

from bulletrov.render.gl import GLUnavailable, create_context
from bulletrov.sensors.base import Truth
from bulletrov.sensors.underwater import camera_rays
from bulletrov.simulation import Simulation
from bulletrov.world.seabed import Seabed
from conftest import scenario, stderr_lines

try:
    create_context().release()
    HAVE_GL = True
except GLUnavailable:
    HAVE_GL = False
needs_gl = pytest.mark.skipif(not HAVE_GL, reason="no OpenGL context on this machine (EGL)")

NEUTRAL = {"base": "minerva", "buoyancy": 460 * 9.81, "cob": [0, 0, -0.12]}
W, H, FOV = 160, 120, 70.0
BOTTOM = 20.0  # depth of the flat bottom [m]


def world_file(tmp_path, obstacles=()):
    path = tmp_path / "w.yaml"
    path.write_text(yaml.safe_dump({"name": "w", "seabed": {"type": "flat", "depth": BOTTOM, "extent": 400.0},
                                    "obstacles": list(obstacles)}))
    return str(path)


def frames(world, renderer, mount, position=(0.0, 0.0, 10.0), **camera):
    """(range [m], body id per pixel, camera depth [m], sensor) of one frame."""
    s = scenario(world=world, vehicle=NEUTRAL, initial={"position_ned": list(position)},
                 simulation={"duration": 0.01},
                 sensors=[{"type": "camera", "rate": 100, "width": W, "height": H, "fov_deg": FOV,
                           "renderer": renderer, "segmentation": True, "mount": mount, **camera}])
    with Simulation(s, engine="bullet") as sim:
        cam = sim.sensors[0]
        assert cam.renderer == renderer
        truth = Truth(0.0, sim.engine.sample(np.zeros(5), np.zeros(6)).copy(), 5)
        _, rng = cam.render(truth)
        p, r_cam = cam.camera_pose(truth)
        return rng, cam.last_segmentation, p, r_cam, dict(sim.engine.world_bodies), sim.engine.body


@needs_gl
def test_gl_range_is_the_metric_range_to_the_seabed_and_agrees_with_tiny(tmp_path):
    world = world_file(tmp_path)
    mount = {"position": [0.0, 0.0, 0.6], "euler_deg": [0, -45, 0]}
    gl, _, p, r_cam, _, _ = frames(world, "gl", mount)
    tiny, *_ = frames(world, "tiny", mount)
    # geometry: a plane at BOTTOM, rays from the camera
    rays = camera_rays(W, H, FOV) @ r_cam.T  # NED, x-scaled camera rays
    expected = (BOTTOM - p[2]) / rays[..., 2] * np.linalg.norm(rays, axis=-1)
    assert np.all(np.isfinite(gl)) and np.all(np.isfinite(tiny))
    assert np.median(np.abs(gl - expected)) < 0.005
    assert np.median(np.abs(gl - tiny)) < 0.02
    centre = gl[H // 2 - 1:H // 2 + 1, W // 2 - 1:W // 2 + 1].mean()
    axis = Seabed("flat", depth=BOTTOM, extent=400.0).raycast(p, r_cam[:, 0], 60.0)
    assert abs(centre - axis) < 0.02 and abs(axis - (BOTTOM - p[2]) * math.sqrt(2)) < 1e-6


@needs_gl
def test_gl_centre_range_over_the_heightmap_matches_the_seabed_raycast():
    probe = scenario(world="seabed")
    seabed = Seabed.from_config(probe.world.seabed)
    n, e = 37.0, -21.0
    mount = {"position": [0.0, 0.0, 0.6], "euler_deg": [0, -60, 0]}
    rng, _, p, r_cam, _, _ = frames("seabed", "gl", mount, position=(n, e, float(seabed.depth_at(n, e)) - 6.0))
    centre = rng[H // 2 - 1:H // 2 + 1, W // 2 - 1:W // 2 + 1].mean()
    assert abs(centre - seabed.raycast(p, r_cam[:, 0], 60.0)) < 0.02


@needs_gl
def test_segmentation_and_silhouette_of_a_box_match_geometry_and_tiny(tmp_path):
    # a 2 m cube 6 m ahead at the camera's height: its front face 5 m away spans 2 atan(1/5) each way
    world = world_file(tmp_path, [{"type": "box", "name": "crate", "size": [2.0, 2.0, 2.0],
                                   "position_ned": [6.0, 0.0, 10.0]}])
    mount = {"position": [1.0, 0.0, 0.0], "euler_deg": [0, 0, 0]}
    gl_rng, gl_ids, p, _, bodies, _ = frames(world, "gl", mount)
    _, tiny_ids, *_ = frames(world, "tiny", mount)
    crate = next(b for b, name in bodies.items() if name == "crate")
    seabed = next(b for b, name in bodies.items() if name == "seabed")
    assert gl_ids[H // 2, W // 2] == crate and gl_ids[-1, W // 2] == seabed and gl_ids[0, 0] == -1
    assert abs(gl_rng[H // 2 - 1:H // 2 + 1, W // 2 - 1:W // 2 + 1].mean() - (5.0 - p[0] + 0.0)) < 0.02
    f_px = 0.5 * H / math.tan(math.radians(FOV) / 2)
    width_px = 2 * f_px * 1.0 / (5.0 - p[0])  # the front face (the sides are hidden behind it)
    row = gl_ids[H // 2] == crate
    assert abs(row.sum() - width_px) <= 1.5
    gl_mask, tiny_mask = gl_ids == crate, tiny_ids == crate
    assert (gl_mask ^ tiny_mask).sum() <= 0.05 * gl_mask.sum()
    ys, xs = np.nonzero(gl_mask)
    yt, xt = np.nonzero(tiny_mask)
    assert abs(ys.mean() - yt.mean()) < 1.0 and abs(xs.mean() - xt.mean()) < 1.0


@needs_gl
def test_the_vehicle_itself_is_drawn_where_tiny_draws_it(tmp_path):
    world = world_file(tmp_path)
    mount = {"position": [-3.0, 0.5, -1.0], "euler_deg": [0, -15, 0]}  # behind, above and to starboard
    _, gl_ids, _, _, _, vehicle = frames(world, "gl", mount, position=(0.0, 0.0, 10.0))
    _, tiny_ids, *_ = frames(world, "tiny", mount, position=(0.0, 0.0, 10.0))
    gl_mask, tiny_mask = gl_ids == vehicle, tiny_ids == vehicle
    assert gl_mask.sum() > 100
    assert (gl_mask & tiny_mask).sum() / (gl_mask | tiny_mask).sum() > 0.85


def _run_camera_scenario(tmp_path, env, renderer="auto"):
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({
        "world": "flat_seabed", "simulation": {"duration": 0.2},
        "sensors": [{"type": "camera", "name": "cam", "rate": 10, "width": 64, "height": 48, "renderer": renderer}]}))
    code = ("import sys; from bulletrov.cli import main; rc = main(['run', sys.argv[1], '--out', sys.argv[2], "
            "'--no-plots', '--no-progress']); print('moderngl' in sys.modules); sys.exit(rc)")
    return subprocess.run([sys.executable, "-c", code, str(tmp_path / "s.yaml"), str(tmp_path / "o")],
                          capture_output=True, text=True, env={**os.environ, **env}, timeout=300)


def test_without_egl_the_camera_falls_back_to_tiny_with_one_line(tmp_path):
    r = _run_camera_scenario(tmp_path, {"__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent"})
    assert r.returncode == 0, r.stderr
    lines = stderr_lines(r.stderr)
    assert len(lines) == 1 and "TinyRenderer" in lines[0] and "cam" in lines[0], r.stderr
    assert (tmp_path / "o/camera/cam_000001.png").is_file()
    (tmp_path / "forced").mkdir()
    forced = _run_camera_scenario(tmp_path / "forced", {"__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent"}, "gl")
    assert forced.returncode == 2 and "renderer: gl" in forced.stderr and len(stderr_lines(forced.stderr)) == 1


def test_no_camera_no_gl(tmp_path):
    code = ("import sys; from bulletrov.cli import main; rc = main(['run', 'demo', '--out', sys.argv[1], "
            "'--no-plots', '--no-progress', '--set', 'simulation.duration=0.1']); "
            "print('moderngl' in sys.modules, 'bulletrov.render.gl' in sys.modules); sys.exit(rc)")
    r = subprocess.run([sys.executable, "-c", code, str(tmp_path / "o")], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split()[-2:] == ["False", "False"]


@pytest.mark.parametrize("renderer", [pytest.param("gl", marks=needs_gl), "tiny"])
def test_depth_camera_writes_the_metric_range_with_its_noise(tmp_path, renderer):
    from bulletrov.cli import main
    import cv2

    std, prop = 0.02, 0.01
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({
        "world": world_file(tmp_path), "vehicle": NEUTRAL, "initial": {"position_ned": [0, 0, 10]},
        "simulation": {"duration": 0.05},
        "sensors": [{"type": "depth_camera", "name": "rgbd", "rate": 100, "width": W, "height": H, "fov_deg": FOV,
                     "renderer": renderer, "mount": {"position": [0, 0, 0.6], "euler_deg": [0, -90, 0]},
                     "depth_noise": {"std": std, "proportional": prop}}]}))
    assert main(["run", str(tmp_path / "s.yaml"), "--out", str(tmp_path / "o"), "--no-plots", "--no-progress"]) == 0
    files = sorted(p.name for p in (tmp_path / "o/camera").iterdir())
    assert "rgbd_depth_000000.png" in files and not any(f.startswith("rgbd_0") for f in files)
    mm = cv2.imread(str(tmp_path / "o/camera/rgbd_depth_000000.png"), cv2.IMREAD_UNCHANGED)
    assert mm.dtype == np.uint16 and mm.shape == (H, W)
    # looking straight down from 10.6 m (0.6 m below the CO; level): range = (20 - 10) |ray| / ray_down
    rays = camera_rays(W, H, FOV)
    true = (BOTTOM - 10.6) * np.linalg.norm(rays, axis=-1)  # the camera's x axis points down
    err = mm / 1000.0 - true
    sigma = std + prop * true
    assert abs(np.mean(err)) < 0.003
    assert abs(np.std(err / sigma) - 1.0) < 0.05


# -- a camera or sonar inside its own hull sees out, as through its housing ------------------------------
@pytest.mark.parametrize("renderer", [pytest.param("gl", marks=needs_gl), "tiny"])
def test_a_camera_at_the_co_inside_the_hull_sees_the_seabed_through_it(tmp_path, renderer):
    """Minerva's CO is inside its frame (the collision boxes span +-0.7 x +-0.41 x +-0.4 m), behind a
    thruster and above the electronics pod: a camera there looking straight down sees the flat bottom
    10 m below, not the pod 0.06 m below it (which a camera outside the hull does see)."""
    world = world_file(tmp_path)
    inside = {"position": [0.0, 0.0, 0.0], "euler_deg": [0, -90, 0]}
    rng, ids, p, r_cam, _, vehicle = frames(world, renderer, inside)
    rays = camera_rays(W, H, FOV) @ r_cam.T
    expected = (BOTTOM - p[2]) / rays[..., 2] * np.linalg.norm(rays, axis=-1)
    assert np.all(np.isfinite(rng))
    assert np.median(np.abs(rng - expected)) < (0.005 if renderer == "gl" else 0.03)
    assert not np.any(ids == vehicle)
    below = {"position": [0.0, 0.0, 0.45], "euler_deg": [0, 90, 0]}  # under the skids, looking up at the hull
    rng_out, ids_out, *_ = frames(world, renderer, below)
    assert np.mean(ids_out == vehicle) > 0.2 and np.nanmin(rng_out) < 0.2


@pytest.mark.parametrize("renderer", [pytest.param("gl", marks=needs_gl)])
def test_a_sonar_at_the_co_inside_the_hull_hears_the_seabed(tmp_path, renderer):
    """A level sonar at Minerva's CO: the seabed's echoes start where the lower edge of the vertical
    aperture (10 deg down) meets the bottom, as for a sonar outside the hull. (Not on TinyRenderer:
    it rasterises the thrusters beside the CO, which cross the sonar's eye plane, for minutes, hidden or
    not; docs/sensors.md.)"""
    from test_sonar import ping

    world = world_file(tmp_path)
    img, son = ping(world, depth=17.0, renderer=renderer, speckle=False, mount={"position": [0, 0, 0],
                                                                            "euler_deg": [0, 0, 0]})
    assert son.inside_hull and son.renderer == renderer
    first = (BOTTOM - 17.0) / math.sin(math.radians(10.0))
    column = img[:, son.n_beams // 2]
    hits = np.nonzero(column > 1e-3 * column.max())[0]
    assert len(hits) and abs(son.ranges[hits[0]] - first) < 0.5, (son.ranges[hits[0]] if len(hits) else None, first)


def test_which_mounts_are_inside_the_hull():
    """BlueROV2's camera sits behind the dome of its electronics tube, inside the frame (x 0.19 of the
    frame's +-0.23 m); Minerva's camera and sonar and BlueROV2's sonar sit outside, on the bow."""
    for vehicle, sensor, inside in (("bluerov2_heavy", "camera", True), ("minerva", "camera", False),
                                    ("minerva", "sonar", False), ("bluerov2_heavy", "sonar", False)):
        s = scenario(vehicle=vehicle, world="flat_seabed", simulation={"duration": 0.01},
                     sensors=[{"type": sensor, "rate": 10, "mount": sensor, "renderer": "tiny",
                               **({"beams": 16, "range_bins": 16} if sensor == "sonar" else
                                  {"width": 16, "height": 16})}])
        with Simulation(s, engine="bullet") as sim:
            assert sim.sensors[0].inside_hull is inside, (vehicle, sensor)



@needs_gl
def test_culling_the_seabed_leaves_out_triangles_and_not_one_bit_of_the_images():
    """The static triangles are culled in runs against the view (render.gl): the camera's and the
    sonar's float images are those of every triangle drawn, bit for bit, over the heightmap, and most
    of the terrain is left out."""
    from bulletrov.frames import ned_to_enu
    from bulletrov._pybullet import pb
    from bulletrov.render.gl import GLRenderer
    from bulletrov.render.scene import scene_of_world
    from bulletrov.sensors.underwater import shading_terms

    s = scenario(world="seabed", initial={"position_ned": [-40, -20, 19], "euler_deg": [0, 0, 20]},
                 simulation={"duration": 0.01},
                 sensors=[{"type": "camera", "mount": "camera", "width": 64, "height": 48, "renderer": "gl"}])
    with Simulation(s, engine="bullet") as sim:
        cam = sim.sensors[0]
        body = cam.ctx.render.body  # not drawn: the camera is turned round its mount
        culled = GLRenderer(scene_of_world(cam.ctx.render), 64, 48, hide_body=body)
        whole = GLRenderer(scene_of_world(cam.ctx.render), 64, 48, hide_body=body)
        whole._cull = lambda view, proj: (np.ones(len(whole._run_first), bool), whole._drawn.copy())  # type: ignore
        try:
            truth = Truth(0.0, sim.engine.sample(np.zeros(5), np.zeros(6)).copy(), 5)
            p, r_cam = cam.camera_pose(truth)
            for yaw in (0.0, 1.5, 3.0, 4.5):  # looking round: other cells in view
                turn = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]])
                r = turn @ r_cam
                eye = ned_to_enu(p)
                view = pb.computeViewMatrix(eye.tolist(), ned_to_enu(p + r[:, 0]).tolist(),
                                            ned_to_enu(-r[:, 2]).tolist(), physicsClientId=cam.client)
                terms = shading_terms(cam.water, float(p[2]), 0.6, 4.0)
                a, ia = culled.camera(view, cam.projection, eye, terms, want_ids=True)
                a, ia = a.copy(), ia.copy()
                b, ib = whole.camera(view, cam.projection, eye, terms, want_ids=True)
                assert np.array_equal(a.view(np.uint32), b.view(np.uint32)) and np.array_equal(ia, ib)
                assert np.count_nonzero(ia == 0) > 0.3 * ia.size  # the seabed (body 0) in view
                g = culled.geometry(view, cam.projection, eye).copy()
                assert np.array_equal(g.view(np.uint32), whole.geometry(view, cam.projection, eye).view(np.uint32))
                runs, _ = culled._cull(view, cam.projection)
                assert runs.mean() < 0.25  # a 70 deg view 60 m deep sees a small part of 256 m x 256 m
        finally:
            culled.release()
            whole.release()


def test_exposure_and_range_in_one_pass_are_the_exposed_image_and_the_range_image():
    from bulletrov.sensors.underwater import auto_gain, expose_with_range

    rs = np.random.default_rng(1)
    img = (rs.random((48, 64, 4), dtype=np.float32) * 1.3 - 0.1).astype(np.float32)
    img[..., 3][rs.random((48, 64)) < 0.2] = 0.0  # no hit
    img[0, 0, 3] = np.nan
    for gain in (None, 2.5):
        rgb, rng = expose_with_range(img, gain)
        g = np.float32(auto_gain(img) if gain is None else gain)  # the float32 product, rounded to uint8
        want = (255.0 * np.clip((img[..., :3] * g).astype(np.float64), 0, 1) + 0.5).astype(np.uint8)
        assert np.array_equal(rgb, want)
        assert rng.dtype == np.float32 and np.array_equal(rng, np.where(img[..., 3] > 0.0, img[..., 3], math.inf))
