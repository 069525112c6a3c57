"""``bulletrov report RUN_DIR``: one self-contained HTML file that opens in a real browser (Debian's
Chromium through Playwright, tests/browser.py) with every image decoded and no request beyond the
file itself; for one vehicle (a camera and a sonar) and for several."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from browser import launch, open_page, require_browser, undecoded_images
from bulletrov.cli import main
from bulletrov.run_report import STRIP_FRAMES, THUMB_WIDTH, spread

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


@pytest.fixture(scope="module")
def camera_run(tmp_path_factory):
    """seabed_sonar_camera for 1.2 s: 7 camera frames and 7 sonar pings (5 Hz), plot.png."""
    out = tmp_path_factory.mktemp("report") / "run"
    assert main(["run", str(SCENARIOS / "seabed_sonar_camera.yaml"), "--out", str(out), "--no-progress",
                 "--set", "simulation.duration=1.2"]) == 0
    return out


@pytest.fixture(scope="module")
def browser():
    require_browser()
    with launch() as b:
        yield b


def test_report_of_a_camera_run_opens_in_a_browser_with_nothing_missing(camera_run, browser, tmp_path):
    out = tmp_path / "r.html"
    assert main(["report", str(camera_run), "--out", str(out)]) == 0
    text = out.read_text()
    # self-contained: every src and href is a data: URI or a link inside the page
    refs = re.findall(r'(?:src|href)="([^"]*)"', text)
    assert refs and all(r.startswith(("data:", "#")) for r in refs), [r[:40] for r in refs if not r.startswith(("data:", "#"))]
    assert "<script" not in text and "@import" not in text and "url(" not in text
    page, log = open_page(browser, out.as_uri())
    assert log.requests == [out.as_uri()]  # the file itself, nothing else (data: URIs are not requests)
    assert log.failed == [] and log.bad_status == [] and log.console_errors == []
    assert undecoded_images(page) == []
    images = page.evaluate("[...document.images].map(i => [i.alt, i.naturalWidth])")
    frames = [alt for alt, _ in images if alt.startswith("camera front")]
    fans = [alt for alt, _ in images if alt.startswith("sonar fls")]
    assert len(frames) == 7 and len(fans) == 7, images
    assert all(w <= THUMB_WIDTH for alt, w in images if alt.startswith(("camera", "sonar")))
    assert [alt for alt, w in images if alt == "plot.png" and w == 1350]  # the plot at its own size
    assert page.title() == "seabed_sonar_camera.yaml: bulletrov report"
    body = page.inner_text("body")
    assert "Resolved scenario" in body and "oculus_m750d" in body and "final_state" in body


def test_report_of_several_vehicles_has_a_section_each(browser, tmp_path):
    run = tmp_path / "fleet"
    assert main(["run", str(SCENARIOS / "two_rovs_collide.yaml"), "--out", str(run), "--no-progress",
                 "--set", "simulation.duration=1"]) == 0
    assert main(["report", str(run)]) == 0
    page, log = open_page(browser, (run / "report.html").as_uri())
    assert log.outside(("file://",)) == [] and log.failed == []
    assert undecoded_images(page) == []
    assert page.evaluate("[...document.querySelectorAll('section')].map(s => s.id)") == ["run", "rov1", "rov2", "scenario"]
    alts = page.evaluate("[...document.images].map(i => i.alt)")
    assert alts.count("fleet.png") == 1 and alts.count("plot.png") == 2


def test_a_bad_run_dir_is_one_line_and_exit_2(tmp_path):
    (tmp_path / "empty").mkdir()
    for bad in (tmp_path / "missing", tmp_path / "empty"):
        p = subprocess.run([sys.executable, "-m", "bulletrov", "report", str(bad)], capture_output=True, text=True)
        assert p.returncode == 2 and p.stdout == ""
        assert len(p.stderr.splitlines()) == 1 and str(bad) in p.stderr and "Traceback" not in p.stderr
    assert not any((tmp_path / "empty").iterdir())  # nothing written


def test_strips_are_bounded_and_spread_over_the_run():
    assert spread(5, STRIP_FRAMES) == [0, 1, 2, 3, 4]
    picked = spread(1000, STRIP_FRAMES)
    assert len(picked) == STRIP_FRAMES and picked[0] == 0 and picked[-1] == 999
    gaps = [b - a for a, b in zip(picked, picked[1:])]
    assert max(gaps) - min(gaps) <= 1
