"""The view's pure geometry (bulletrov.view.geometry): NED -> the viewer's ENU frame, attitudes, the
seabed's mesh, sensor mounts, against hand-derived values."""

import math

import numpy as np
import pytest

from bulletrov.frames import quat_enu_flu_from_ned_frd, quat_from_euler, quat_to_rotation
from bulletrov.view import geometry as geo


def test_a_point_in_ned_is_east_north_up_on_screen():
    # 1 m north, 2 m east, 3 m down: x = east, y = north, z = -down (below the surface)
    assert geo.viewer_from_ned([1.0, 2.0, 3.0]).tolist() == [2.0, 1.0, -3.0]
    pts = geo.viewer_from_ned(np.array([[0.0, 0.0, 19.0], [-60.0, -22.0, 5.0]]))
    assert pts.tolist() == [[0.0, 0.0, -19.0], [-22.0, -60.0, -5.0]]


@pytest.mark.parametrize("yaw_deg, forward", [(0, [0, 1, 0]), (90, [1, 0, 0]), (180, [0, -1, 0]), (-90, [-1, 0, 0])])
def test_a_level_vehicle_points_where_its_heading_says_and_its_top_is_up(yaw_deg, forward):
    q = quat_from_euler(0.0, 0.0, math.radians(yaw_deg))
    r = quat_to_rotation(geo.quat_viewer_from_ned_frd(q))  # body FLU -> viewer
    np.testing.assert_allclose(r @ [1, 0, 0], forward, atol=1e-12)   # forward
    np.testing.assert_allclose(r @ [0, 0, 1], [0, 0, 1], atol=1e-12)  # FLU up is screen up


def test_nose_up_pitch_raises_the_bow_and_starboard_roll_lowers_the_starboard_side():
    r = quat_to_rotation(geo.quat_viewer_from_ned_frd(quat_from_euler(0.0, math.radians(30), 0.0)))
    np.testing.assert_allclose(r @ [1, 0, 0], [0, math.cos(math.radians(30)), 0.5], atol=1e-12)
    r = quat_to_rotation(geo.quat_viewer_from_ned_frd(quat_from_euler(math.radians(20), 0.0, 0.0)))
    starboard = r @ [0, -1, 0]  # FLU -y is starboard
    assert starboard[2] == pytest.approx(-math.sin(math.radians(20)))


def test_attitudes_agree_with_the_simulators_own_conversion():
    rng = np.random.default_rng(3)
    q = rng.normal(size=(50, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    ours = geo.quat_viewer_from_ned_frd(q)
    for a, b in zip(ours, q):
        ref = quat_enu_flu_from_ned_frd(b)
        np.testing.assert_allclose(quat_to_rotation(a), quat_to_rotation(ref), atol=1e-12)


def test_the_seabed_mesh_puts_each_depth_at_its_north_east_and_faces_up():
    depths = np.array([[10.0, 11.0, 12.0], [13.0, 14.0, 15.0]])  # rows north -> south, columns west -> east
    verts, faces = geo.terrain_mesh(depths, north_max=4.0, east_min=-2.0, resolution=2.0)
    assert verts.shape == (6, 3) and faces.shape == (4, 3)
    # row 0 is the northern edge (north 4), row 1 two metres south; column j at east -2 + 2 j
    np.testing.assert_allclose(verts, [[-2, 4, -10], [0, 4, -11], [2, 4, -12], [-2, 2, -13], [0, 2, -14], [2, 2, -15]])
    tri = verts[faces]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    assert np.all(normals[:, 2] > 0)  # counter-clockwise seen from above


def test_a_large_heightmap_is_subsampled_but_keeps_its_edges():
    depths = np.fromfunction(lambda i, j: 20 + 0.01 * i + 0.02 * j, (1001, 601))
    verts, faces = geo.terrain_mesh(depths, north_max=500.0, east_min=-300.0, resolution=1.0, max_cells=100)
    assert verts[:, 0].min() == -300 and verts[:, 0].max() == 300
    assert verts[:, 1].min() == -500 and verts[:, 1].max() == 500
    assert len(verts) <= 102 * 102
    corner = verts[np.argmin(verts[:, 0] - verts[:, 1])]  # north-west corner: depth 20
    assert corner[2] == pytest.approx(-20.0)


def test_a_camera_pitched_down_30_deg_looks_forward_and_down():
    p, wxyz = geo.mount_pose_flu([0.75, 0.0, 0.05], [0.0, -30.0, 0.0])
    np.testing.assert_allclose(p, [0.75, 0.0, -0.05])  # FRD z down -> FLU z up
    r = quat_to_rotation(wxyz)  # OpenCV camera axes in body FLU
    np.testing.assert_allclose(r @ [0, 0, 1], [math.cos(math.radians(30)), 0, -0.5], atol=1e-12)  # the view
    np.testing.assert_allclose(r @ [1, 0, 0], [0, -1, 0], atol=1e-12)  # image right = starboard
    assert (r @ [0, 1, 0])[2] < 0  # image down points down


def test_nearest_and_latest_samples():
    t = np.array([0.0, 0.5, 1.0, 1.5])
    assert [geo.nearest_index(t, x) for x in (-1, 0.2, 0.25, 0.3, 1.4, 9)] == [0, 0, 0, 1, 3, 3]
    assert [geo.latest_index(t, x) for x in (-1, 0.0, 0.7, 9)] == [-1, 0, 1, 3]
    assert geo.heading_deg(-math.pi / 2) == pytest.approx(270.0)
    assert geo.heading_deg(-1e-9) == 0.0 and geo.heading_deg(2 * math.pi + math.radians(10)) == pytest.approx(10.0)


def test_the_sonar_fan_outline_is_closed_and_spans_its_ranges_and_aperture():
    fan = geo.fan_outline(130.0, 1.0, 40.0)
    np.testing.assert_allclose(fan[0], fan[-1])
    r = np.linalg.norm(fan, axis=1)
    assert r.min() == pytest.approx(1.0) and r.max() == pytest.approx(40.0)
    bearing = np.degrees(np.arctan2(fan[:, 1], fan[:, 0]))
    assert bearing.min() == pytest.approx(-65.0) and bearing.max() == pytest.approx(65.0)
    assert geo.subsample_indices(10, 4).tolist() == [0, 3, 6, 9]
    assert geo.polyline_segments(np.zeros((3, 3))).shape == (2, 2, 3)
