"""What the plots draw, read back from the figures' lines (no pixels): attitude on readable axes, the
engines' difference in compare.png, the cross-track error per path segment, several vehicles in time
linear in their number, and the sonar fan's gain and overlay."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from bulletrov.recording import plot_series as series
from bulletrov.recording import plots
from bulletrov.recording.outputs import RunFolder
from bulletrov.simulation import Simulation
from bulletrov.config import load_scenario
from conftest import run

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def lines(ax) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    return {line.get_label(): (np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float))
            for line in ax.lines}


def pieces(x: np.ndarray, y: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """The parts of a line between its NaN breaks."""
    cut = np.flatnonzero(np.isnan(y))
    bounds = [-1, *cut, len(y)]
    return [(x[a + 1:b], y[a + 1:b]) for a, b in zip(bounds[:-1], bounds[1:]) if b - a > 1]


def read_csv(path: Path) -> dict[str, np.ndarray]:
    data = np.genfromtxt(path, delimiter=",", names=True)
    return {name: data[name] for name in data.dtype.names}


# -- attitude ---------------------------------------------------------------------------------------
@given(st.lists(st.floats(-1e4, 1e4, allow_nan=False), min_size=1, max_size=50))
def test_wrapped_angles_are_within_180_deg_and_the_same_direction(angles_deg):
    rad = np.radians(angles_deg)
    w = series.wrap_deg(rad)
    assert np.all((w >= -180.0) & (w < 180.0))
    assert np.allclose(np.cos(np.radians(w)), np.cos(rad), atol=1e-9)
    assert np.allclose(np.sin(np.radians(w)), np.sin(rad), atol=1e-9)


@pytest.fixture(scope="module")
def turning():
    """The demo: thrusters 4 and 5 at 700 and 1000 RPM, circling at a steady -15.6 deg/s for 120 s
    (1850 deg of yaw, five turns), on the reference engine (the plots are the same for both)."""
    return run("reference", inputs={"rpm": [0, 0, 0, 700, 1000]}, simulation={"duration": 120},
               output={"rate": 10})


def test_attitude_stays_within_180_deg_on_a_run_that_turns_for_120_s(turning):
    yaw_true = turning.euler()[:, 2]
    unwound = np.degrees(np.unwrap(yaw_true))
    assert unwound[-1] < -1700  # the run does turn: about five full turns
    fig = plots.run_figure(turning, title="demo.yaml")
    t, yaw = lines(plots.axis(fig, "yaw"))["yaw"]
    finite = yaw[np.isfinite(yaw)]
    assert np.all(np.abs(finite) <= 180.0)
    assert plots.axis(fig, "yaw").get_ylim()[0] >= -190 and plots.axis(fig, "yaw").get_ylim()[1] <= 190
    # each piece between the breaks is the true heading, continuous (steps of the yaw rate, 1.6 deg per row)
    parts = pieces(t, yaw)
    crossings = int((-180.0 - unwound[-1]) // 360.0) + 1  # of -180, -540, ... deg by the turning heading
    assert len(parts) == 1 + crossings == 6
    for pt, py in parts:
        assert np.max(np.abs(np.diff(py)), initial=0) < 5.0
        i = np.searchsorted(turning.times, pt)
        assert np.allclose(np.cos(np.radians(py)), np.cos(yaw_true[i]), atol=1e-9)
    # roll and pitch on their own axis, scaled to them (a degree or so), not flattened by the yaw
    roll_pitch = plots.axis(fig, "attitude")
    drawn = lines(roll_pitch)
    assert set(drawn) == {"roll", "pitch"}
    assert np.allclose(drawn["roll"][1], np.degrees(turning.euler()[:, 0]))
    low, high = roll_pitch.get_ylim()
    values = np.concatenate([drawn["roll"][1], drawn["pitch"][1]])
    assert high - low < 3 * (values.max() - values.min()) and high - low < 10


def test_the_track_is_equal_aspect_with_its_start_and_end_marked(turning):
    fig = plots.run_figure(turning)
    ax = plots.axis(fig, "track")
    assert ax.get_aspect() == 1.0
    drawn = lines(ax)
    (e0,), (n0,) = drawn["_start"]
    (e1,), (n1,) = drawn["_end"]
    assert (n0, e0) == tuple(turning.data[0, 0:2]) and (n1, e1) == tuple(turning.data[-1, 0:2])


# -- compare.png ------------------------------------------------------------------------------------
def test_the_difference_panels_of_compare_are_the_engines_difference(tmp_path):
    """compare.png's difference panels are Bullet minus reference, row by row, in cm and deg: checked
    against the two engines' timeseries.csv, written by the same runs."""
    scenario = load_scenario(str(SCENARIOS / "demo.yaml"), ["simulation.duration=20", "output.rate=20"])
    results = {}
    for name in ("bullet", "reference"):
        with Simulation(scenario, engine=name, observers=[RunFolder(tmp_path / name, scenario, plots=False)]) as sim:
            results[name] = sim.run()
    fig = plots.compare_figure(results["bullet"], results["reference"], title="demo.yaml")
    a, b = read_csv(tmp_path / "bullet" / "timeseries.csv"), read_csv(tmp_path / "reference" / "timeseries.csv")
    position = lines(plots.axis(fig, "position"))
    for name in ("north", "east", "down"):
        t, cm = position[name]
        assert np.allclose(t, a["t"], rtol=0, atol=1e-9)
        assert np.allclose(cm, 100.0 * (a[name] - b[name]), rtol=0, atol=1e-6)  # the CSV's 10 digits
    t, horizontal = position["horizontal distance"]
    assert np.allclose(horizontal, 100 * np.hypot(a["north"] - b["north"], a["east"] - b["east"]), atol=1e-6)
    assert np.max(horizontal) > 0.1  # the engines do differ (by about a centimetre)
    attitude = lines(plots.axis(fig, "attitude"))
    for name in ("roll", "pitch", "yaw"):
        diff = (a[name] - b[name] + np.pi) % (2 * np.pi) - np.pi
        assert np.allclose(attitude[name][1], np.degrees(diff), rtol=0, atol=1e-6)
    velocity = lines(plots.axis(fig, "velocity"))
    assert np.allclose(velocity["v"][1], 100.0 * (a["v"] - b["v"]), atol=1e-6)
    rate = lines(plots.axis(fig, "rate"))
    assert np.allclose(rate["r"][1], np.degrees(a["r"] - b["r"]), atol=1e-6)


# -- control.png ------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def lawn_mower():
    """LOS B on a short lawn mower (12 m legs, 6 m apart, two legs) with the shipped current: three
    segments, two 90 deg corners, each switched 2 m before the corner (the acceptance radius)."""
    scenario = load_scenario(str(SCENARIOS / "lawnmower_current_los_b.yaml"), [
        "control.modules.0.path.length=12", "control.modules.0.path.width=6", "control.modules.0.path.legs=2",
        "simulation.duration=75"])
    with Simulation(scenario) as sim:
        return sim.run()


def test_cross_track_is_drawn_per_segment_with_no_jump_at_the_corners(lawn_mower):
    r = lawn_mower
    log = r.control_log
    index, e = log[:, 4], log[:, 5]
    assert len(np.unique(index[np.isfinite(index)])) >= 3
    assert np.max(np.abs(np.diff(e))) > 1.0  # the guidance's own e jumps at the switches (the old spikes)
    fig = plots.control_figure(r, title="lawnmower_current_los_b.yaml")
    drawn = lines(plots.axis(fig, "cross_track"))
    # the fastest the cross-track can change: the speed over ground, over one control period (0.1 s)
    speed = np.max(np.linalg.norm(r.data[:, 7:10], axis=1)) + 0.05  # + the current (0.05 m/s)
    period = 0.1
    count = 0
    for label in ("_cross-track, even segments", "_cross-track, odd segments"):
        t, y = drawn[label]
        for pt, py in pieces(t, y):
            count += 1
            assert np.max(np.abs(np.diff(py)), initial=0.0) <= speed * period + 1e-9, label
    assert count >= 3  # one piece per segment at least
    # the pieces together are the guidance's cross-track at every row
    from bulletrov.recording.timeseries import hold

    held = hold(log, r.times)
    both = np.where(np.isnan(drawn["_cross-track, even segments"][1]), drawn["_cross-track, odd segments"][1],
                    drawn["_cross-track, even segments"][1])
    keep = ~np.isnan(drawn["_cross-track, even segments"][0])
    assert np.allclose(both[keep][np.isfinite(held[:, 4])], held[np.isfinite(held[:, 4]), 4])
    # the distance to the whole path is continuous through the corners
    t, dist = drawn["_distance to the path"]
    assert np.max(np.abs(np.diff(dist))) <= speed * np.max(np.diff(t)) + 1e-9


def test_heading_in_control_png_is_wrapped(lawn_mower):
    fig = plots.control_figure(lawn_mower)
    for label, (_, y) in lines(plots.axis(fig, "heading")).items():
        assert np.all(np.abs(y[np.isfinite(y)]) <= 180.0), label


# -- fleet.png --------------------------------------------------------------------------------------
def fake_fleet(n: int, rows: int = 200):
    """n straight tracks 10 m apart (RunResults made by hand: what a fleet's plots receive)."""
    from bulletrov.result import RunResult
    from bulletrov.sample import SampleLayout

    layout = SampleLayout(5)
    t = np.arange(rows) * 0.1
    out = {}
    for i in range(n):
        data = np.zeros((rows, layout.size))
        data[:, 0] = 0.5 * t
        data[:, 1] = 10.0 * i
        data[:, 2] = 5.0
        data[:, 7] = 0.5
        data[:, layout.q_ned_frd.start] = 1.0
        out[f"rov{i + 1}"] = RunResult(engine="bullet", columns=layout.columns, times=t, data=data, steps=rows,
                                       dt=0.1, wall_time=1.0, n_thrusters=5)
    return out


def test_a_fleet_figure_has_lines_linear_in_the_vehicles():
    """One line per vehicle in each panel and its track's two end marks, never one per pair: 4 times
    the vehicles, 4 times the lines (14 and 56 vehicles: 91 and 1540 pairs)."""
    counts = {}
    for n in (14, 56):
        fig = plots.fleet_figure(fake_fleet(n), title="many.yaml")
        counts[n] = sum(len(ax.lines) for ax in fig.axes)
        gap = lines(plots.axis(fig, "gap"))
        assert np.allclose(gap["the closest two"][1], 10.0)  # the neighbours 10 m apart
    assert counts[56] - counts[14] == 5 * (56 - 14)  # track, start, end, depth, speed per vehicle


# -- sonar fan --------------------------------------------------------------------------------------
def test_the_fan_gain_undoes_the_transmission_loss():
    """An echo that falls off as the two-way transmission loss alone (a face-on reflector at every
    range) shows the same grey at every range: the time-varied gain is 40 log10 r + 2 alpha r."""
    from bulletrov.sensors.acoustics import time_varied_gain_db, to_display, transmission_loss_db

    r = np.linspace(1.0, 40.0, 64)
    echo = np.power(10.0, -transmission_loss_db(r, 0.2) / 10.0)[:, None] * np.ones((1, 16))
    gain = time_varied_gain_db(r, 0.2)
    assert gain[0] == 0 and gain[-1] == pytest.approx(40 * math.log10(40) + 2 * 0.2 * 39, abs=1e-9)
    shown = to_display(echo, 50.0, gain)
    assert np.all(shown == 255)
    plain = to_display(echo, 50.0)
    assert plain[-1, 0] == 0 and plain[0, 0] == 255  # without it the far echo is 64 dB down: black


def test_the_fan_png_draws_outline_and_range_rings():
    from bulletrov.recording.sonar_fan import COLOUR_BGR, FanOverlay, ring_ranges
    from bulletrov.sensors.acoustics import fan_maps

    height, r_min, r_max, fov = 512, 1.0, 40.0, math.radians(130)
    col, _ = fan_maps(height, 512, fov, r_min, r_max)
    overlay = FanOverlay(height, col.shape[1], r_min, r_max, fov, 50.0)
    img = overlay.apply(np.zeros(col.shape, dtype=np.uint8))
    assert img.shape == (*col.shape, 3)
    assert list(ring_ranges(r_min, r_max)) == [10.0, 20.0, 30.0]
    centre_x, scale = col.shape[1] / 2.0 - 0.5, height / r_max
    for r in (10.0, 20.0, 30.0, r_max):  # straight ahead, each ring crosses the centre line
        row = height - 0.5 - min(r * scale, height - 1.0)  # [px] where it should (the outer arc inside)
        near = np.arange(max(int(row) - 1, 0), int(row) + 3)
        green = img[near, int(centre_x), 1].astype(float)  # one pixel's worth of line, anti-aliased over two
        assert green.sum() >= 0.9 * COLOUR_BGR[1], r
        assert abs(np.sum(near * green) / green.sum() - row) <= 1.0, r
    assert np.all(img[int(height - 0.5 - 15.0 * scale), int(centre_x)] == 0)  # between rings (15 m): untouched
