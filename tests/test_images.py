"""The image files of a run folder (bulletrov.recording.images): written off the loop in the order the
images were taken, the writer bounded; a run killed keeps every image written and an index of exactly
those; Ctrl-C drains the queue (every frame taken is written, the video finished). Subprocess tests of
the command as a user runs it."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from bulletrov.recording.images import ImageWriter

CAMERA = {"vehicle": "minerva", "world": "seabed",
          "initial": {"position_ned": [-40, -20, 19], "euler_deg": [0, 0, 20]},
          "simulation": {"dt": 0.01, "duration": 1.0e6, "seed": 1}, "output": {"plots": False, "rate": 10},
          "sensors": [{"type": "camera", "name": "front", "mount": "camera", "rate": 10, "width": 64, "height": 48,
                       "video": True, "depth_image": True},
                      {"type": "sonar", "name": "fls", "rate": 10, "beams": 32, "range_bins": 32}]}


def test_the_writer_runs_jobs_in_order_with_at_most_depth_waiting():
    w = ImageWriter(depth=2)
    gate, done, waiting = threading.Event(), [], []
    w.submit(lambda: (gate.wait(), done.append(0)))
    for i in range(1, 3):  # the first job holds the thread: two more fit in the queue
        w.submit(lambda i=i: done.append(i))
    t = threading.Thread(target=lambda: (w.submit(lambda: done.append(3)), waiting.append("in")))
    t.start()
    t.join(0.5)
    assert waiting == []  # the fourth waits while two wait
    gate.set()
    t.join()
    w.close()
    assert done == [0, 1, 2, 3] and waiting == ["in"]


def test_an_error_in_a_job_is_raised_on_the_loop_and_the_jobs_after_it_dropped():
    w = ImageWriter()
    done = []
    w.submit(lambda: 1 / 0)
    w.submit(lambda: done.append(1))
    with pytest.raises(ZeroDivisionError):
        w.close()
    assert done == []


def test_commits_run_in_the_order_given_while_the_jobs_run_side_by_side():
    w = ImageWriter(depth=4, workers=2)
    first, committed = threading.Event(), []
    w.submit(lambda: (first.wait(), "a")[1], committed.append)  # the first job finishes last
    w.submit(lambda: (first.set(), "b")[1], committed.append)
    w.close()
    assert committed == ["a", "b"]


def test_an_error_in_a_later_job_keeps_the_commits_before_it():
    w = ImageWriter(depth=4, workers=2)
    first, committed = threading.Event(), []
    w.submit(lambda: (first.wait(), 0)[1], committed.append)
    w.submit(lambda: (first.set(), 1 / 0), committed.append)  # fails while the first still runs
    with pytest.raises(ZeroDivisionError):
        w.close()
    assert committed == [0]


def start(tmp_path: Path) -> tuple[subprocess.Popen, Path]:
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(CAMERA))
    out = tmp_path / "o"
    p = subprocess.Popen([sys.executable, "-m", "bulletrov", "run", str(tmp_path / "s.yaml"), "--out", str(out),
                          "--no-progress", "--no-plots"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return p, out


def index(path: Path) -> list[list[str]]:
    """The complete lines of an index CSV after its header."""
    if not path.exists():
        return []
    return [ln.split(",") for ln in path.read_text().split("\n")[1:-1]]  # the last piece: "" or unfinished


def wait_for_frames(p: subprocess.Popen, path: Path, n: int, timeout: float = 300.0) -> None:
    t0 = time.monotonic()
    while len(index(path)) < n:
        assert p.poll() is None, p.communicate()
        assert time.monotonic() - t0 < timeout, "no frames"
        time.sleep(0.05)


def check_index(out: Path) -> tuple[int, int]:
    """Every image an index lists is there and whole; (camera frames, sonar pings) listed."""
    import cv2

    cam = index(out / "camera/front.csv")
    for t, i, name in cam:
        assert name == f"front_{int(i):06d}.png"
        assert cv2.imread(str(out / "camera" / name)).shape == (48, 64, 3)
        depth = cv2.imread(str(out / f"camera/front_depth_{int(i):06d}.png"), cv2.IMREAD_UNCHANGED)
        assert depth.dtype == np.uint16
    assert [int(i) for _, i, _ in cam] == list(range(len(cam)))
    assert [float(t) for t, _, _ in cam] == pytest.approx([0.1 * k for k in range(len(cam))])
    son = index(out / "sensors/sonar/fls.csv")
    for _, i, png, npy in son:
        assert np.load(out / "sensors/sonar" / npy).shape == (32, 32)
        assert cv2.imread(str(out / "sensors/sonar" / png)) is not None
    return len(cam), len(son)


def test_a_killed_run_keeps_every_image_its_index_lists(tmp_path):
    p, out = start(tmp_path)
    wait_for_frames(p, out / "camera/front.csv", 5)
    p.send_signal(signal.SIGKILL)
    p.wait()
    frames, pings = check_index(out)
    assert frames >= 5 and pings >= 1


def test_ctrl_c_drains_the_queue_and_finishes_the_video(tmp_path):
    import cv2

    p, out = start(tmp_path)
    wait_for_frames(p, out / "camera/front.csv", 5)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=300)
    assert p.returncode == 130, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    frames, pings = check_index(out)
    taken = summary["sensors"]
    assert frames == taken["front"]["samples"] and pings == taken["fls"]["samples"]  # none lost in the queue
    cap = cv2.VideoCapture(str(out / "camera/front.mp4"))
    assert int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == frames
