"""The view in the browser: a viser server with the world, the vehicles, their tracks and contacts, a
timeline and the panels beside the scene (viser glue; the geometry is :mod:`bulletrov.view.geometry`).

One :class:`Viewer` serves a replay (every sample known, :func:`replay`) or a live run (samples
appended while the run goes, :mod:`bulletrov.view.live`): the scene shows the time of the slider;
a live view follows the newest sample unless the slider is moved back.

Scene tree (names the page's scene state holds, world ENU, see :mod:`bulletrov.view.geometry`):
``/world/{seabed, rocks, pipeline, NAME, surface}``, ``/vehicles/NAME`` (the body FLU frame at the CO,
its URDF meshes, camera frustums and sonar fans as children), ``/tracks/NAME``, ``/contacts/NAME``.
"""

from __future__ import annotations

import contextlib
import io
import math
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from bulletrov.view import geometry as geo
from bulletrov.view.scene import MeshPart

#: the view's updates per second of wall time (playback and a live run alike)
MAX_UPDATES_PER_S = 30.0
#: points of a track line sent to the page at most
MAX_TRACK_POINTS = 4000
#: a live view redraws its track lines at most this often [s of wall time]
TRACK_PERIOD_S = 0.5
#: contact points drawn at most (evenly spaced over those so far)
MAX_CONTACT_POINTS = 3000
SPEEDS = ("1x", "10x", "100x")
#: each vehicle's colour, in turn [0..255 RGB]
PALETTE = ((255, 140, 0), (30, 144, 255), (50, 205, 50), (220, 20, 60), (186, 85, 211), (0, 206, 209))


class Samples:
    """A vehicle's samples, growing (live) or whole (replay): times [s], NED positions, attitudes
    (w x y z, NED/FRD), body velocities and thruster RPM."""

    def __init__(self, n_thrusters: int, capacity: int = 1024) -> None:
        self._n = 0
        self._t = np.zeros(capacity)
        self._p = np.zeros((capacity, 3))
        self._q = np.zeros((capacity, 4))
        self._nu = np.zeros((capacity, 6))
        self._rpm = np.zeros((capacity, n_thrusters))
        self.lock = threading.Lock()

    @classmethod
    def of(cls, t: np.ndarray, p_ned: np.ndarray, q: np.ndarray, nu: np.ndarray, rpm: np.ndarray) -> "Samples":
        s = cls(rpm.shape[1], capacity=max(1, len(t)))
        s.append(t, p_ned, q, nu, rpm)
        return s

    def append(self, t: np.ndarray, p_ned: np.ndarray, q: np.ndarray, nu: np.ndarray, rpm: np.ndarray) -> None:
        with self.lock:
            m = len(t)
            if self._n + m > len(self._t):
                cap = max(2 * len(self._t), self._n + m)
                for name in ("_t", "_p", "_q", "_nu", "_rpm"):
                    old = getattr(self, name)
                    new = np.zeros((cap,) + old.shape[1:])
                    new[:self._n] = old[:self._n]
                    setattr(self, name, new)
            k = slice(self._n, self._n + m)
            self._t[k], self._p[k], self._q[k], self._nu[k], self._rpm[k] = t, p_ned, q, nu, rpm
            self._n += m

    def __len__(self) -> int:
        return self._n

    @property
    def t(self) -> np.ndarray:
        return self._t[:self._n]

    def at(self, i: int) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(t, p_ned, q_ned_frd, nu, rpm) of sample ``i``."""
        with self.lock:
            return float(self._t[i]), self._p[i].copy(), self._q[i].copy(), self._nu[i].copy(), self._rpm[i].copy()

    def track(self, max_points: int = MAX_TRACK_POINTS, upto: int | None = None) -> np.ndarray:
        """Positions (k, 3) in the viewer's frame of samples 0..upto (every one, or evenly spaced)."""
        with self.lock:
            n = self._n if upto is None else min(self._n, upto + 1)
            idx = geo.subsample_indices(n, max_points)
            return geo.viewer_from_ned(self._p[idx])


class FrameStore:
    """The images of one camera or sonar: times [s] and a way to get each image (a file, or kept)."""

    def __init__(self, name: str, kind: str, mount: tuple[np.ndarray, np.ndarray] | None,
                 config: dict[str, Any], keep: int = 300) -> None:
        self.name, self.kind, self.mount, self.config = name, kind, mount, config
        self.times: list[float] = []
        self._items: list[Path | np.ndarray] = []
        self._keep = keep
        self.lock = threading.Lock()

    def add(self, t: float, item: Path | np.ndarray) -> None:
        with self.lock:
            self.times.append(float(t))
            self._items.append(item)
            if len(self.times) > self._keep and not isinstance(item, Path):
                del self.times[0], self._items[0]

    def nearest(self, t: float) -> tuple[int, float, Any] | None:
        """(index, time, image item) of the frame nearest ``t`` [s]; None when there is none."""
        with self.lock:
            if not self.times:
                return None
            i = geo.nearest_index(np.asarray(self.times), t)
            return i, self.times[i], self._items[i]


def load_image(item: Any) -> np.ndarray | None:
    """An RGB uint8 image from a PNG file, kept as an array, or drawn by a callable; None when it cannot
    be read."""
    if isinstance(item, np.ndarray):
        return item
    if callable(item):
        img = np.asarray(item())
        return np.repeat(img[..., None], 3, axis=2) if img.ndim == 2 else img
    try:
        from PIL import Image

        with Image.open(item) as im:
            return np.asarray(im.convert("RGB"))
    except (OSError, ValueError):
        return None


@dataclass
class VehicleSpec:
    """What the view draws of one vehicle."""

    name: str
    parts: list[MeshPart]
    samples: Samples
    frames: list[FrameStore] = field(default_factory=list)
    contacts_t: list[float] = field(default_factory=list)
    contacts_ned: list[list[float]] = field(default_factory=list)


def _quiet() -> contextlib.AbstractContextManager[Any]:
    """viser prints a panel of URLs when it starts and a line when it stops: bulletrov prints its own."""
    return contextlib.redirect_stdout(io.StringIO())


class Viewer:
    """The scene and GUI of one run (replay or live) on a viser server bound to ``host:port``."""

    def __init__(self, world_parts: list[MeshPart], vehicles: list[VehicleSpec], seabed: Any, title: str,
                 host: str = "127.0.0.1", port: int = 8080, live: bool = False, t_end: float = 0.0,
                 dt_row: float = 0.1) -> None:
        import viser

        with _quiet():
            self.server = viser.ViserServer(host=host, port=port, label=title, verbose=False)
        self.host = host
        self.live = live
        self.seabed = seabed
        self.vehicles = vehicles
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self._playing = False
        self._t_end = t_end
        self._shown: dict[str, Any] = {}
        self._track_sent = 0.0
        self._changed = threading.Event()
        gui, scene = self.server.gui, self.server.scene
        gui.configure_theme(show_share_button=False, control_width="large", dark_mode=True)
        self.server.scene.set_up_direction("+z")
        self._build_world(world_parts)
        self._build_vehicles()
        with gui.add_folder("Time"):
            self.slider = gui.add_slider("t [s]", min=0.0, max=max(t_end, dt_row), step=dt_row, initial_value=0.0)
            self.play = gui.add_button_group("playback", ("play", "pause"))
            self.speed = gui.add_dropdown("speed", SPEEDS, initial_value="1x")
            self.follow = gui.add_dropdown("follow", ("free", *[v.name for v in vehicles]),
                                           initial_value=vehicles[0].name if vehicles else "free")
            self.follow_live = gui.add_checkbox("follow the run", True, visible=live)
        with gui.add_folder("Numbers"):
            self.numbers = gui.add_markdown("")
        self.images: dict[tuple[str, str], Any] = {}
        blank = np.zeros((8, 8, 3), dtype=np.uint8)
        for v in vehicles:
            for fs in v.frames:
                with gui.add_folder(f"{v.name}: {fs.kind} {fs.name}"):
                    self.images[(v.name, fs.name)] = gui.add_image(blank, label=f"{fs.name} (t = -)")
        self.slider.on_update(lambda _: self._on_slider())
        self.play.on_click(lambda e: self._set_playing(e.target.value == "play"))
        self.follow.on_update(lambda _: self.show(self.slider.value))
        self._initial_camera()
        self.show(0.0)
        self._thread = threading.Thread(target=self._loop, name="bulletrov-view", daemon=True)
        self._thread.start()

    # -- the scene ---------------------------------------------------------------------------------
    @property
    def url(self) -> str:
        host = self.host if self.host not in ("0.0.0.0", "::") else "127.0.0.1"
        return f"http://{host}:{self.server.get_port()}"

    def _build_world(self, parts: list[MeshPart]) -> None:
        scene = self.server.scene
        scene.add_light_hemisphere("/lights/sky", sky_color=(200, 225, 255), ground_color=(120, 110, 90),
                                   intensity=1.6)
        scene.add_light_directional("/lights/sun", intensity=1.2, position=(0.0, 0.0, 50.0))
        lo, hi = np.array([-50.0, -50.0]), np.array([50.0, 50.0])
        for p in parts:
            rgb = tuple(int(round(255 * c)) for c in p.rgb)
            scene.add_mesh_simple(f"/world/{p.name}", p.vertices, p.faces, color=rgb, flat_shading=False,
                                  side="double" if p.name == "seabed" else "front")
            lo, hi = np.minimum(lo, p.vertices[:, :2].min(0)), np.maximum(hi, p.vertices[:, :2].max(0))
        for v in self.vehicles:
            if len(v.samples):
                tr = v.samples.track()
                lo, hi = np.minimum(lo, tr[:, :2].min(0) - 20), np.maximum(hi, tr[:, :2].max(0) + 20)
        verts, faces = geo.flat_bottom_mesh(0.0, ((lo[1], lo[0]), (hi[1], hi[0])))
        scene.add_mesh_simple("/world/surface", verts, faces, color=(90, 160, 220), opacity=0.18, side="double",
                              cast_shadow=False, receive_shadow=False)
        scene.add_grid("/world/grid", width=float(hi[0] - lo[0]), height=float(hi[1] - lo[1]), cell_size=10.0,
                       position=(float(lo[0] + hi[0]) / 2, float(lo[1] + hi[1]) / 2, 0.0), plane="xy",
                       section_size=50.0, cell_color=(70, 110, 150), section_color=(90, 140, 190))

    def _build_vehicles(self) -> None:
        scene = self.server.scene
        self.nodes: dict[str, Any] = {}
        self.frustums: dict[tuple[str, str], Any] = {}
        self.tracks: dict[str, Any] = {}
        for k, v in enumerate(self.vehicles):
            color = PALETTE[k % len(PALETTE)]
            self.nodes[v.name] = scene.add_frame(f"/vehicles/{v.name}", axes_length=0.6, axes_radius=0.02)
            for p in v.parts:
                scene.add_mesh_simple(f"/vehicles/{v.name}/{p.name}", p.vertices, p.faces,
                                      color=tuple(int(round(255 * c)) for c in p.rgb))
            scene.add_label(f"/vehicles/{v.name}/label", v.name, position=(0.0, 0.0, 0.8))
            for fs in v.frames:
                pos, wxyz = fs.mount if fs.mount is not None else (np.zeros(3), geo.rotation_to_wxyz(
                    geo.R_FLU_FRD @ geo.R_MOUNT_CV))
                if fs.kind == "camera":
                    w, h = float(fs.config.get("width", 320)), float(fs.config.get("height", 240))
                    self.frustums[(v.name, fs.name)] = scene.add_camera_frustum(
                        f"/vehicles/{v.name}/{fs.name}", fov=math.radians(float(fs.config.get("fov_deg", 70.0))),
                        aspect=w / h, scale=0.5, color=color, wxyz=wxyz, position=pos)
                else:  # a sonar's horizontal fan in its mount's axes (x forward, y right, z down)
                    rng = fs.config.get("range") or [1.0, 40.0]
                    fov = (fs.config.get("fov_deg") or [130.0, 20.0])[0]
                    outline = geo.fan_outline(float(fov), float(rng[0]), float(rng[1])) @ geo.R_MOUNT_CV
                    scene.add_line_segments(f"/vehicles/{v.name}/{fs.name}", geo.polyline_segments(outline),
                                            colors=color, thickness=2.0, thickness_units="screen", wxyz=wxyz,
                                            position=pos)
            self.tracks[v.name] = None
            self._draw_track(v, color)

    def _draw_track(self, v: VehicleSpec, color: tuple[int, int, int]) -> None:
        pts = v.samples.track()
        if len(pts) < 2:
            return
        self.tracks[v.name] = self.server.scene.add_line_segments(
            f"/tracks/{v.name}", geo.polyline_segments(pts), colors=color, thickness=3.0, thickness_units="screen")

    def _initial_camera(self) -> None:
        if not self.vehicles or not len(self.vehicles[0].samples):
            return
        p = geo.viewer_from_ned(self.vehicles[0].samples.at(0)[1])
        cam = self.server.initial_camera
        cam.look_at = tuple(p)
        cam.position = tuple(p + np.array([-6.0, -8.0, 5.0]))

    # -- time --------------------------------------------------------------------------------------
    def _on_slider(self) -> None:
        self.show(float(self.slider.value))

    def _set_playing(self, playing: bool) -> None:
        with self._lock:
            self._playing = playing
            if playing and self.slider.value >= self._t_end - 1e-9 and not self.live:
                self.slider.value = 0.0

    def show(self, t: float) -> None:
        """Draw the scene and the panels as they were at simulated time ``t`` [s]."""
        with self._lock:
            rows = ["| | " + " | ".join(v.name for v in self.vehicles) + " |",
                    "|---|" + "---|" * len(self.vehicles)]
            cells: dict[str, list[str]] = {k: [] for k in ("t [s]", "depth [m]", "altitude [m]", "speed [m/s]",
                                                             "heading [deg]", "roll, pitch [deg]", "RPM")}
            follow = self.follow.value
            with self.server.atomic():
                for v in self.vehicles:
                    if not len(v.samples):
                        for c in cells.values():
                            c.append("-")
                        continue
                    i = geo.nearest_index(v.samples.t, t)
                    ti, p_ned, q, nu, rpm = v.samples.at(i)
                    p = geo.viewer_from_ned(p_ned)
                    node = self.nodes[v.name]
                    node.position = p
                    node.wxyz = geo.quat_viewer_from_ned_frd(q)
                    eul = np.degrees(geo.euler_from_wxyz(q))
                    bottom = float(self.seabed.depth_at(p_ned[0], p_ned[1])) if self.seabed is not None else math.inf
                    cells["t [s]"].append(f"{ti:.2f}")
                    cells["depth [m]"].append(f"{p_ned[2]:.2f}")
                    cells["altitude [m]"].append(f"{bottom - p_ned[2]:.2f}" if math.isfinite(bottom) else "-")
                    cells["speed [m/s]"].append(f"{float(np.linalg.norm(nu[:3])):.2f}")
                    cells["heading [deg]"].append(f"{geo.heading_deg(math.radians(eul[2])):.1f}")
                    cells["roll, pitch [deg]"].append(f"{eul[0]:.1f}, {eul[1]:.1f}")
                    cells["RPM"].append(" ".join(f"{r:.0f}" for r in rpm) or "-")
                    self._show_frames(v, ti)
                    self._show_contacts(v, ti)
                    if follow == v.name:
                        self._follow(p)
                self.numbers.content = "\n".join(rows + [f"| {k} | " + " | ".join(c) + " |" for k, c in cells.items()])

    def _show_frames(self, v: VehicleSpec, t: float) -> None:
        for fs in v.frames:
            found = fs.nearest(t)
            key = (v.name, fs.name)
            if found is None or self._shown.get(key) == found[0]:
                continue
            img = load_image(found[2])
            if img is None:
                continue
            self._shown[key] = found[0]
            handle = self.images[key]
            handle.image = img
            handle.label = f"{fs.name} (t = {found[1]:.2f} s)"
            if key in self.frustums:
                self.frustums[key].image = img

    def _show_contacts(self, v: VehicleSpec, t: float) -> None:
        k = int(np.searchsorted(np.asarray(v.contacts_t), t, side="right")) if v.contacts_t else 0
        key = ("contacts", v.name)
        if self._shown.get(key) == k:
            return
        self._shown[key] = k
        old = self._shown.get(("contacts-node", v.name))
        if k == 0:
            if old is not None:
                old.visible = False
            return
        pts = np.asarray(v.contacts_ned[:k], dtype=float).reshape(-1, 3)
        pts = geo.viewer_from_ned(pts[geo.subsample_indices(len(pts), MAX_CONTACT_POINTS)])
        self._shown[("contacts-node", v.name)] = self.server.scene.add_point_cloud(
            f"/contacts/{v.name}", pts.astype(np.float32), colors=(255, 30, 30), point_size=0.12,
            point_shape="circle")

    def _follow(self, p: np.ndarray) -> None:
        for client in self.server.get_clients().values():
            cam = client.camera
            offset = np.asarray(cam.position) - np.asarray(cam.look_at)
            if not np.all(np.isfinite(offset)) or np.linalg.norm(offset) < 1e-6:
                offset = np.array([-6.0, -8.0, 5.0])
            with client.atomic():
                cam.look_at = tuple(p)
                cam.position = tuple(p + offset)

    # -- the loop: playback, and a live run's new samples -----------------------------------------
    def notify(self) -> None:
        """A live run has new samples (called from the run's thread: cheap)."""
        self._changed.set()

    def _loop(self) -> None:
        period = 1.0 / MAX_UPDATES_PER_S
        last = time.monotonic()
        while not self._stop.wait(period):
            now = time.monotonic()
            elapsed, last = now - last, now
            try:
                if self.live and self._changed.is_set():
                    self._changed.clear()
                    self._live_update(now)
                elif self._playing:
                    speed = float(self.speed.value.rstrip("x"))
                    t = min(float(self.slider.value) + elapsed * speed, self._t_end)
                    self.slider.value = t
                    if t >= self._t_end:
                        self._playing = False
            except Exception as e:  # noqa: BLE001 - the view must never stop the run
                if not self._stop.is_set():
                    import sys

                    print(f"bulletrov: view: {type(e).__name__}: {e}", file=sys.stderr)

    def _live_update(self, now: float) -> None:
        t_new = max((float(v.samples.t[-1]) for v in self.vehicles if len(v.samples)), default=0.0)
        self._t_end = t_new
        self.slider.max = max(t_new, self.slider.step)
        if now - self._track_sent >= TRACK_PERIOD_S:
            self._track_sent = now
            for k, v in enumerate(self.vehicles):
                self._draw_track(v, PALETTE[k % len(PALETTE)])
        if self.follow_live.value and not self._playing:
            if self.slider.value != t_new:
                self.slider.value = t_new
            else:
                self.show(t_new)

    def finish(self) -> None:
        """A live run ended: draw its last sample and whole tracks."""
        self._live_update(math.inf)
        for k, v in enumerate(self.vehicles):
            self._draw_track(v, PALETTE[k % len(PALETTE)])

    def close(self) -> None:
        """Stop the loop and the server (its thread ends; the port is free)."""
        self._stop.set()
        self._thread.join(timeout=2.0)
        with _quiet():
            self.server.stop()


def serve_forever(viewer: Viewer, on_interrupt: Callable[[], None] | None = None) -> None:
    """Keep the view open until Ctrl-C (or SIGTERM), then close it."""
    try:
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        if on_interrupt is not None:
            on_interrupt()
    finally:
        viewer.close()
