"""The 3D view in a real browser: Debian's chromium driven by Playwright (nothing downloaded), the view
served by ``bulletrov view`` / ``bulletrov run --view`` as a user starts them, on 127.0.0.1.

The vehicle's position is read from the page's own scene state: viser's client keeps every scene node's
three.js object in ``viewer.mutable.current.nodeRefFromName`` (client/src/ViewerContext.ts, filled in
SceneTree.tsx), reached here through React's fiber tree from the page's root element, taken relative to
viser's root node ``''`` (its world frame), and compared with timeseries.csv in the world frame (ENU on
screen: x = east, y = north, z = -down)."""

import csv
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]
BOUND = 600.0  #: seconds: a generous bound on any one wait (the machine is loaded)
LIVE_S = 40  #: simulated (and, paced, wall) seconds of the live run: the page has time to load and watch

pytest.importorskip("viser", reason="the view needs viser (pip install 'bulletrov[view]')")
playwright_api = pytest.importorskip("playwright.sync_api", reason="the browser tests need playwright (pip)")
if not os.access(CHROMIUM, os.X_OK):
    pytest.skip(f"no {CHROMIUM} (Debian's chromium package)", allow_module_level=True)

#: the world position of a scene node, from the page's scene state (None until the node exists)
NODE_POSITION = """
(name) => {
  const root = document.getElementById('root');
  const key = root && Object.keys(root).find(k => k.startsWith('__reactContainer$'));
  if (!key) return null;
  const stack = [root[key]];
  while (stack.length) {
    const f = stack.pop();
    if (!f) continue;
    const v = f.memoizedProps && f.memoizedProps.value;
    if (v && v.mutable && v.mutable.current && v.mutable.current.nodeRefFromName) {
      const refs = v.mutable.current.nodeRefFromName;
      const o = refs[name], root = refs[''];
      if (!o || !root) return null;
      o.updateWorldMatrix(true, false);
      // relative to viser's root node: three.js itself is Y-up, viser's world (set_up_direction +z) a
      // rotated group above the root
      const e = root.matrixWorld.clone().invert().multiply(o.matrixWorld).elements;
      return [e[12], e[13], e[14]];
    }
    if (f.child) stack.push(f.child);
    if (f.sibling) stack.push(f.sibling);
  }
  return null;
}
"""


def bulletrov(*args: str) -> list[str]:
    return [sys.executable, "-m", "bulletrov", *args]


def run_folder(tmp: Path, name: str, scenario: str, duration: float, *extra: str) -> Path:
    out = tmp / name
    subprocess.run(bulletrov("run", scenario, "--out", str(out), "--no-progress", "--no-plots",
                             "--set", f"simulation.duration={duration:g}", *extra),
                   check=True, capture_output=True, text=True, timeout=BOUND)
    return out


class Served:
    """A ``bulletrov`` process serving a view: its URL from the line it prints, stopped by its PID."""

    def __init__(self, args: list[str]) -> None:
        self.proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.lines: list[str] = []
        deadline = time.monotonic() + BOUND
        while time.monotonic() < deadline:
            line = self.proc.stdout.readline()
            if not line:
                raise AssertionError(f"exited {self.proc.wait()}: {self.proc.stderr.read()}")
            self.lines.append(line)
            m = re.search(r"(http://127\.0\.0\.1:\d+) \(Ctrl-C to stop\)", line)
            if m:
                self.url = m.group(1)
                return
        raise AssertionError("no URL printed")

    def stop(self) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        return self.proc.wait(timeout=BOUND)


def timeseries_at(folder: Path, t: float) -> np.ndarray:
    """(east, north, -down) of the row at time ``t`` of folder/timeseries.csv."""
    with (folder / "timeseries.csv").open() as f:
        for row in csv.DictReader(f):
            if abs(float(row["t"]) - t) < 1e-9:
                return np.array([float(row["east"]), float(row["north"]), -float(row["down"])])
    raise AssertionError(f"no row at t = {t}")


@pytest.fixture(scope="module")
def browser():
    with playwright_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory):
    return run_folder(tmp_path_factory.mktemp("view"), "demo", "demo", LIVE_S)


def open_page(browser, url: str):
    page = browser.new_page(viewport={"width": 1280, "height": 800})
    page.set_default_timeout(BOUND * 1000)
    requests: list[str] = []
    page.on("request", lambda r: requests.append(r.url))
    page.goto(url)
    return page, requests


def wait_position(page, node: str, expected: np.ndarray | None = None, tol: float = 2e-3) -> np.ndarray:
    """The node's world position once it exists (and, with ``expected``, once it is there)."""
    deadline = time.monotonic() + BOUND
    last = None
    while time.monotonic() < deadline:
        last = page.evaluate(NODE_POSITION, node)
        if last is not None and (expected is None or np.allclose(last, expected, atol=tol)):
            return np.array(last)
        time.sleep(0.2)
    raise AssertionError(f"{node}: at {last}, expected {expected}")


def set_time(page, t: float) -> None:
    box = page.locator(".mantine-NumberInput-input").first  # the t [s] slider's own number box
    box.fill(f"{t:g}")  # each change is sent as it is typed


def only_local(requests: list[str], url: str) -> list[str]:
    host = url.split("//")[1]
    return [r for r in requests if not (r.startswith(("data:", "blob:")) or r.split("//")[1].split("/")[0] == host)]


def test_replay_shows_the_vehicle_where_the_run_put_it(browser, demo_run, tmp_path):
    view = Served(bulletrov("view", str(demo_run), "--port", "0"))
    try:
        page, requests = open_page(browser, view.url)
        start = timeseries_at(demo_run, 0.0)
        np.testing.assert_allclose(start, [0.0, 0.0, -5.0])  # the demo starts 5 m deep at the origin
        wait_position(page, "/vehicles/minerva", start)
        set_time(page, 12.5)
        there = timeseries_at(demo_run, 12.5)
        assert np.linalg.norm(there - start) > 1.0  # it has moved by then
        wait_position(page, "/vehicles/minerva", there)
        shot = tmp_path / "replay.png"
        page.screenshot(path=str(shot))
        from PIL import Image

        pixels = np.asarray(Image.open(shot).convert("L"), dtype=float)[:, :860]  # the 3D view, not the panel
        assert pixels.std() > 5.0, "the 3D view is blank"
        assert only_local(requests, view.url) == []
        page.close()
    finally:
        assert view.stop() == 0


def test_two_vehicles_and_their_tracks_in_the_replay_of_two_rovs_collide(browser, tmp_path_factory):
    folder = run_folder(tmp_path_factory.mktemp("fleet"), "two", "two_rovs_collide", 12)
    view = Served(bulletrov("view", str(folder), "--port", "0"))
    try:
        page, requests = open_page(browser, view.url)
        set_time(page, 6)
        for name in ("rov1", "rov2"):
            wait_position(page, f"/vehicles/{name}", timeseries_at(folder / name, 6.0))
            assert wait_position(page, f"/tracks/{name}") is not None
        set_time(page, 12)
        assert wait_position(page, "/contacts/rov1") is not None  # they touched at 9.35 s
        assert only_local(requests, view.url) == []
        page.close()
    finally:
        assert view.stop() == 0


def test_live_view_moves_with_the_run_writes_the_same_bytes_and_ends_on_ctrl_c(browser, demo_run, tmp_path):
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
    from output_digest import _strip as strip_wall_clock, folder_digest

    out = tmp_path / "live"
    view = Served(bulletrov("run", "demo", "--out", str(out), "--no-progress", "--no-plots", "--realtime",
                            "--set", f"simulation.duration={LIVE_S}", "--view", "--port", "0"))
    try:
        page, requests = open_page(browser, view.url)
        seen: list[np.ndarray] = []  # positions the page showed while the run went (once drawn)
        deadline = time.monotonic() + BOUND
        while time.monotonic() < deadline and not (out / "summary.json").exists():
            p = page.evaluate(NODE_POSITION, "/vehicles/minerva")
            if p is not None and np.any(p) and (not seen or np.linalg.norm(np.array(p) - seen[-1]) > 0.05):
                seen.append(np.array(p))
            time.sleep(0.25)
        assert len(seen) >= 2, f"the vehicle did not move on the page while the run went: {seen}"
        assert only_local(requests, view.url) == []
        page.close()
        assert view.proc.poll() is None  # the run has ended, the view stays open
    finally:
        code = view.stop()
    assert code == 0  # Ctrl-C ends the view at once
    # the same bytes as without --view; summary.json compared without its wall-clock figures and without
    # the paced run's lag behind the wall clock (``realtime``: the --realtime the page needs to watch it)
    paced, plain = (json.loads((f / "summary.json").read_text()) for f in (out, demo_run))
    assert paced.pop("realtime") is not None and plain.pop("realtime", None) is None
    assert folder_digest(out).keys() == folder_digest(demo_run).keys()
    for name, digest in folder_digest(out).items():
        if name != "summary.json":
            assert digest == folder_digest(demo_run)[name], name
    assert strip_wall_clock(paced) == strip_wall_clock(plain)
