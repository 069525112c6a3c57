"""Camera: off-screen frames with the underwater appearance, capture command."""

import numpy as np
import pytest
import yaml

from bulletrov.cli import main
from bulletrov.sensors.base import Truth
from bulletrov.simulation import Simulation
from bulletrov.world.seabed import Seabed
from conftest import scenario

NEUTRAL = {"base": "minerva", "buoyancy": 460 * 9.81, "cob": [0, 0, -0.12]}


def frame_at_altitude(altitude, water="coastal", exposure="auto", lamps=0.0, width=160, height=120, renderer="auto"):
    """A frame looking straight down at the default seabed from ``altitude`` [m] above it."""
    probe = scenario(world="seabed")
    n, e = 60.0, 40.0
    depth = float(Seabed.from_config(probe.world.seabed).depth_at(n, e)) - altitude
    s = scenario(world="seabed", vehicle=NEUTRAL, initial={"position_ned": [n, e, depth]},
                 simulation={"duration": 0.01},
                 sensors=[{"type": "camera", "rate": 100, "width": width, "height": height, "water": water,
                           "exposure": exposure, "lamps": {"power": lamps}, "renderer": renderer,
                           "mount": {"position": [0.0, 0.0, 0.45], "euler_deg": [0, -90, 0]}}])
    with Simulation(s, engine="bullet") as sim:
        cam = sim.sensors[0]
        truth = Truth(0.0, sim.engine.sample(np.zeros(5), np.zeros(6)).copy(), 5)
        return cam.render(truth)


def contrast(rgb):
    lum = rgb.astype(float).mean(axis=2)
    return lum.std() / lum.mean()


def test_frame_is_not_blank_and_has_the_configured_size():
    rgb, rng = frame_at_altitude(3.0, exposure="auto", lamps=0.6, width=320, height=240)
    assert rgb.shape == (240, 320, 3) and rgb.dtype == np.uint8
    assert rgb.std() > 5.0
    assert np.all(np.isfinite(rng)) and 2.0 < np.median(rng) < 5.0  # the seabed fills the view


@pytest.mark.parametrize("renderer", ["auto", "tiny"])
def test_haze_grows_with_distance(renderer):
    c = [contrast(frame_at_altitude(a, renderer=renderer)[0]) for a in (1.5, 4.0, 8.0)]
    assert c[0] > c[1] > c[2]
    assert c[2] < 0.7 * c[0]


@pytest.mark.parametrize("water,renderer", [("clear_ocean", "auto"), ("coastal", "auto"), ("coastal", "tiny")])
def test_red_fades_first(water, renderer):
    near = frame_at_altitude(1.5, water=water, lamps=1.0, renderer=renderer)[0].reshape(-1, 3).mean(axis=0)
    far = frame_at_altitude(8.0, water=water, lamps=1.0, renderer=renderer)[0].reshape(-1, 3).mean(axis=0)
    assert far[0] / far[1] < near[0] / near[1]
    assert far[0] / far[2] < near[0] / near[2]  # red fades faster than blue too


def test_turbid_water_is_hazier_than_clear():
    # at 22 m, turbid water is dark without the lamps (as it is): compare with the lamps on
    clear = contrast(frame_at_altitude(4.0, water="clear_ocean", lamps=1.0)[0])
    turbid = contrast(frame_at_altitude(4.0, water="turbid", lamps=1.0)[0])
    assert turbid < clear


def test_run_writes_frames_video_and_depth(tmp_path):
    out = tmp_path / "out"
    assert main(["run", "seabed_camera", "--out", str(out), "--no-plots", "--no-progress",
                 "--set", "simulation.duration=2"]) == 0
    files = sorted(p.name for p in (out / "camera").iterdir())
    assert "front_000000.png" in files and "front_000010.png" in files and "front_000011.png" not in files
    assert "front_depth_000000.png" in files and "front.mp4" in files
    index = (out / "camera/front.csv").read_text().splitlines()
    assert index[0] == "t,frame,file" and index[2] == "0.2,1,front_000001.png"
    import cv2

    img = cv2.imread(str(out / "camera/front_000005.png"))
    assert img.shape == (240, 320, 3) and img.std() > 5
    cap = cv2.VideoCapture(str(out / "camera/front.mp4"))
    assert int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == 11


def test_capture_writes_only_frames_at_the_given_times(tmp_path):
    out = tmp_path / "cap"
    assert main(["capture", "seabed_camera", "--at", "0.5,2", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["camera"]
    index = (out / "camera/front.csv").read_text().splitlines()[1:]
    assert [row.split(",")[0] for row in index] == ["0.5", "2"]


def test_camera_needs_the_bullet_engine(tmp_path, capsys):
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({"engine": "reference", "simulation": {"duration": 1},
                                                     "sensors": [{"type": "camera"}]}))
    assert main(["run", str(tmp_path / "s.yaml"), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "sensors.0.type" in err and "bullet" in err and not (tmp_path / "o").exists()
