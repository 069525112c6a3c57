"""The rasteriser: moderngl on a headless EGL context (a GPU where there is one, Mesa's llvmpipe on a
CPU), drawing a :class:`~bulletrov.render.scene.Scene` with PyBullet's view and projection matrices.

Two passes share the scene's buffers:

* :meth:`GLRenderer.camera`: the underwater appearance of :mod:`bulletrov.sensors.underwater` per
  fragment (surface colour lit as TinyRenderer lights it, sunlight attenuated with depth, the lamps'
  falloff, beam attenuation, sun and lamp backscatter), the range [m] from the eye, the body id.
* :meth:`GLRenderer.geometry`: range [m], cosine of the incidence angle and acoustic reflectivity per
  pixel, for the sonar.

The image is drawn upside down (the projection's y negated), so that rows read back top row first.

Each renderer owns its EGL context and makes it current around everything it does (building, drawing,
reading back), restoring whichever context was current before: OpenGL calls go to the
thread's current context, and moderngl does not switch contexts by itself. Without that, the
objects of one sensor (a camera's framebuffer, textures, programs: small integers, the same in every
context) would be those of the sensor built last, and a sonar beside a camera read the camera's
framebuffer (mostly empty, partly uninitialised).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from bulletrov.render.scene import Part, Scene

#: TinyRenderer's light as the camera sets it (world ENU direction, ambient and diffuse coefficients)
LIGHT_DIRECTION = (0.2, 0.1, 1.0)
AMBIENT = 0.55
DIFFUSE = 0.55

_VERTEX = """
#version 330
uniform mat4 proj;
uniform mat4 view;
uniform mat4 model;
in vec3 in_pos;
in vec3 in_normal;
in vec2 in_uv;
in vec4 in_color;   // rgb, textured (1) or not (0)
in vec2 in_extra;   // acoustic reflectivity, body id
out vec3 v_world;
out vec3 v_normal;
out vec2 v_uv;
out vec4 v_color;
flat out vec2 v_extra;
void main() {
    vec4 w = model * vec4(in_pos, 1.0);
    v_world = w.xyz;
    v_normal = mat3(model) * in_normal;
    v_uv = in_uv;
    v_color = in_color;
    v_extra = in_extra;
    gl_Position = proj * view * w;
}
"""

_CAMERA_FRAGMENT = """
#version 330
uniform vec3 eye;
uniform sampler2D tex;
uniform vec3 light_dir;
uniform float ambient;
uniform float diffuse;
uniform vec3 c;
uniform vec3 kd;
uniform vec3 b_inf;
uniform vec3 b;
uniform float sun;
uniform float lamp_power;
uniform float lamp_range;
in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
in vec4 v_color;
flat in vec2 v_extra;
layout(location = 0) out vec4 out_radiance;   // rgb radiance before exposure, a: range [m]
layout(location = 1) out int out_body;         // body id + 1 (0: water)
void main() {
    vec3 n = normalize(v_normal);
    float r = length(v_world - eye);
    vec3 albedo = v_color.rgb;
    if (v_color.a > 0.5) albedo *= texture(tex, v_uv).rgb;
    vec3 J = albedo * (ambient + diffuse * max(dot(n, light_dir), 0.0));
    float z = max(-v_world.z, 0.0);
    float lamp = lamp_power / (1.0 + (r / lamp_range) * (r / lamp_range));
    float r_lamp = min(r, 2.0 * lamp_range);
    vec3 trans = exp(-c * r);
    vec3 irr = sun * exp(-kd * z) + lamp * trans;
    vec3 back = 0.05 * lamp_power * b * (vec3(1.0) - exp(-2.0 * c * r_lamp)) / (2.0 * c);
    out_radiance = vec4(J * irr * trans + b_inf * (vec3(1.0) - trans) + back, r);
    out_body = int(v_extra.y + 0.5) + 1;
}
"""

_GEOMETRY_FRAGMENT = """
#version 330
uniform vec3 eye;
in vec3 v_world;
in vec3 v_normal;
flat in vec2 v_extra;
layout(location = 0) out vec4 out_geometry;   // range [m], cos(incidence), reflectivity, body id + 1
void main() {
    vec3 d = v_world - eye;
    float r = length(d);
    float cosi = abs(dot(normalize(v_normal), d / r));
    out_geometry = vec4(r, cosi, v_extra.x, v_extra.y + 1.0);
}
"""



class GLUnavailable(RuntimeError):
    """No OpenGL 3.3 context could be created (no EGL, no moderngl)."""


def create_context() -> Any:
    """A headless moderngl context on EGL; raises :class:`GLUnavailable` saying why not."""
    try:
        import moderngl
    except ImportError as e:
        raise GLUnavailable(f"moderngl is not installed ({e})") from None
    try:
        return moderngl.create_standalone_context(backend="egl", require=330)
    except Exception as e:  # glcontext raises plain Exceptions: no libEGL, no device, no GL 3.3
        raise GLUnavailable(" ".join(str(e).split()) or type(e).__name__) from None


def _flip_y(proj: Any) -> np.ndarray:
    """PyBullet's column-major projection with y negated (rows then read back top first)."""
    p = np.asarray(proj, dtype=np.float32).reshape(4, 4).copy()  # rows of this array are GL's columns
    p[:, 1] *= -1.0
    return p


#: side of the square cells [m] that static parts are merged by (one draw call per cell and texture)
CELL = 32.0


@dataclass
class _Batch:
    """Parts drawn by one call: static ones merged per cell in world coordinates, moving ones per link."""

    body: int  #: the link's body (moving batches), -1 for static ones
    link: int
    texture: str | None
    meshes: list[np.ndarray] = field(default_factory=list)  #: (n, 14) vertex rows
    indices: list[np.ndarray] = field(default_factory=list)
    count: int = 0


def _rows(part: Part, transform: np.ndarray) -> np.ndarray:
    """(n, 14) float32 vertex rows of a part with ``transform`` applied: x y z, normal, u v, colour and
    textured flag, reflectivity, body id."""
    m = part.mesh
    v = m.vertices @ transform[:3, :3].T + transform[:3, 3]
    n = m.normals @ transform[:3, :3].T
    extra = np.tile([part.rgba[0], part.rgba[1], part.rgba[2], 1.0 if part.texture else 0.0, part.reflectivity,
                     float(part.body)], (len(v), 1))
    return np.hstack([v, n, m.uvs, extra]).astype(np.float32)


class GLRenderer:
    """Draws one :class:`Scene` into off-screen images of one size (see the module docstring), every
    body but ``hide_body``.

    llvmpipe spends about as long on a draw call as on a few hundred triangles, so the static parts
    are merged in world coordinates per cell of :data:`CELL` metres (and texture), each cell drawn
    when its bounding sphere meets the view; each moving link is one draw with its pose."""

    def __init__(self, scene: Scene, width: int, height: int, ctx: Any = None, hide_body: int | None = None) -> None:
        import moderngl

        self.mgl = moderngl
        self.ctx = ctx if ctx is not None else create_context()
        self.scene = scene
        self.width, self.height = int(width), int(height)
        self.hide_body = hide_body  #: a body not drawn (the own vehicle of a sensor inside its hull)
        #: seconds per phase of each camera frame (setup, draw, raster, readback), when a benchmark sets a dict
        self.timings: dict[str, list[float]] | None = None
        self._t = 0.0
        with self.ctx:  # this renderer's context, whichever was current (see the module docstring)
            self._build(scene)

    def _build(self, scene: Scene) -> None:
        ctx = self.ctx
        self._camera_prog = ctx.program(vertex_shader=_VERTEX, fragment_shader=_CAMERA_FRAGMENT)
        self._geometry_prog = ctx.program(vertex_shader=_VERTEX, fragment_shader=_GEOMETRY_FRAGMENT)
        self._textures: dict[str, Any] = {}
        batches: dict[tuple, _Batch] = {}
        for part in scene.parts:
            if part.static:
                world = scene.pose(part)
                c = world[:3, :3] @ part.bounds[0] + world[:3, 3]
                key: tuple = ("static", int(c[0] // CELL), int(c[1] // CELL), part.texture)
                rows = _rows(part, world)
                batch = batches.setdefault(key, _Batch(-1, -1, part.texture))
            else:
                key = ("link", part.body, part.link, part.texture)
                rows = _rows(part, part.local)
                batch = batches.setdefault(key, _Batch(part.body, part.link, part.texture))
            batch.meshes.append(rows)
            batch.indices.append(part.mesh.indices + batch.count)
            batch.count += len(rows)
        self._batches: list[tuple[_Batch, Any, Any, Any]] = []
        centres, radii = [], []
        fmt = ("3f 3f 2f 4f 2f", "in_pos", "in_normal", "in_uv", "in_color", "in_extra")
        for batch in batches.values():
            verts = np.vstack(batch.meshes)
            vbo = ctx.buffer(np.ascontiguousarray(verts).tobytes())
            ibo = ctx.buffer(np.ascontiguousarray(np.vstack(batch.indices), dtype=np.uint32).tobytes())
            cam = ctx.vertex_array(self._camera_prog, [(vbo, *fmt)], index_buffer=ibo, index_element_size=4)
            geo = ctx.vertex_array(self._geometry_prog, [(vbo, "3f 3f 8x 16x 2f", "in_pos", "in_normal", "in_extra")],
                                   index_buffer=ibo, index_element_size=4)
            lo, hi = verts[:, :3].min(axis=0), verts[:, :3].max(axis=0)
            centre = 0.5 * (lo + hi)
            centres.append(centre.astype(float))
            radii.append(float(np.linalg.norm(verts[:, :3] - centre, axis=1).max()))
            tex = self._texture(batch.texture) if batch.texture else None
            self._batches.append((batch, cam, geo, tex))
            batch.meshes, batch.indices = [], []
        self._local_centres = np.array(centres).reshape(-1, 3)
        self._centres = self._local_centres.copy()
        self._radii = np.array(radii, dtype=float)
        self._moving = [i for i, (b, _, _, _) in enumerate(self._batches) if b.body >= 0]
        self._drawn = np.array([self.hide_body is None or b.body != self.hide_body for b, _, _, _ in self._batches],
                               dtype=bool)
        self._identity = np.eye(4, dtype=np.float32).tobytes()
        size = (self.width, self.height)
        self._radiance = ctx.texture(size, 4, dtype="f4")
        self._body = ctx.texture(size, 1, dtype="i4")
        self._depth = ctx.depth_renderbuffer(size)
        self._fbo_ids = ctx.framebuffer(color_attachments=[self._radiance, self._body], depth_attachment=self._depth)
        self._fbo = ctx.framebuffer(color_attachments=[self._radiance], depth_attachment=self._depth)
        self._fbo_body = ctx.framebuffer(color_attachments=[self._body])  # its own clear: an int image
        prog = self._camera_prog
        prog["light_dir"].value = tuple(np.asarray(LIGHT_DIRECTION) / np.linalg.norm(LIGHT_DIRECTION))
        prog["ambient"].value = AMBIENT
        prog["diffuse"].value = DIFFUSE
        prog["tex"].value = 0
        self._uniforms: dict[tuple[int, str], Any] = {}  #: the values last given to each program
        self._proj: tuple[Any, bytes] = (None, b"")  #: the last projection and its flipped bytes
        self._rgba = np.empty((self.height, self.width, 4), dtype=np.float32)
        self._ids = np.empty((self.height, self.width), dtype=np.int32)

    def _texture(self, path: str) -> Any:
        tex = self._textures.get(path)
        if tex is None:
            from PIL import Image

            with Image.open(path) as im:
                img = np.asarray(im.convert("RGB"))[::-1]  # GL's rows run from the bottom
            tex = self.ctx.texture((img.shape[1], img.shape[0]), 3, np.ascontiguousarray(img).tobytes())
            tex.build_mipmaps()
            tex.filter = (self.mgl.LINEAR_MIPMAP_NEAREST, self.mgl.LINEAR)
            self._textures[path] = tex
        return tex

    def _models(self) -> list[bytes]:
        """Column-major model matrices of every batch now (identity for the static ones)."""
        out = [self._identity] * len(self._batches)
        for i in self._moving:
            b = self._batches[i][0]
            world = self.scene.link_pose(b.body, b.link)
            out[i] = np.ascontiguousarray(world.T, dtype=np.float32).tobytes()
            self._centres[i] = world[:3, :3] @ self._local_centres[i] + world[:3, 3]
        return out

    def _visible(self, view: Any, proj: Any) -> np.ndarray:
        """Which batches' bounding spheres meet the view frustum (planes of the view-projection matrix)."""
        vp = (np.asarray(proj, dtype=float).reshape(4, 4).T @ np.asarray(view, dtype=float).reshape(4, 4).T)
        planes = np.array([vp[3] + vp[0], vp[3] - vp[0], vp[3] + vp[1], vp[3] - vp[1], vp[3] + vp[2], vp[3] - vp[2]])
        planes /= np.linalg.norm(planes[:, :3], axis=1, keepdims=True)
        dist = self._centres @ planes[:, :3].T + planes[:, 3]
        return np.all(dist >= -self._radii[:, None], axis=1)

    def _mark(self, phase: str) -> None:
        """With :attr:`timings`: the time since the last mark, as ``phase``."""
        if self.timings is not None:
            now = time.perf_counter()
            self.timings.setdefault(phase, []).append(now - self._t)
            self._t = now

    def _set(self, prog: Any, key: str, value: Any) -> None:
        """A uniform, sent only when it differs from what the program holds."""
        slot = (id(prog), key)
        if self._uniforms.get(slot) != value:
            prog[key].value = value
            self._uniforms[slot] = value

    def _begin(self, prog: Any, view: Any, proj: Any, eye: np.ndarray, fbo: Any,
               clear: tuple[float, float, float, float]) -> list[bytes | None]:
        fbo.use()
        self.ctx.viewport = (0, 0, self.width, self.height)
        fbo.clear(*clear, depth=1.0)
        self.ctx.enable(self.mgl.DEPTH_TEST)
        self.ctx.disable(self.mgl.CULL_FACE)
        self.ctx.depth_func = "<"
        if self._proj[0] is not proj:
            self._proj = (proj, _flip_y(proj).tobytes())
        prog["proj"].write(self._proj[1])
        prog["view"].write(np.asarray(view, dtype=np.float32).tobytes())
        prog["eye"].value = tuple(float(v) for v in eye)
        models = self._models()
        visible = self._visible(view, proj) & self._drawn
        return [m if v else None for m, v in zip(models, visible)]

    def camera(self, view: Any, proj: Any, eye_enu: np.ndarray, water: dict[str, Any],
               want_ids: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
        """Draw the camera pass. ``water``: c, kd, b_inf, b (3 each), sun, lamp_power, lamp_range and
        ``background`` (the colour where no surface is). Returns (float32 (h, w, 4): radiance RGB before
        exposure and range [m] (0 where nothing), body id per pixel (-1: water) or None); the arrays are
        reused by the next call."""
        with self.ctx:
            return self._camera(view, proj, eye_enu, water, want_ids)

    def _camera(self, view: Any, proj: Any, eye_enu: np.ndarray, water: dict[str, Any],
                want_ids: bool) -> tuple[np.ndarray, np.ndarray | None]:
        self._t = time.perf_counter()
        prog = self._camera_prog
        fbo = self._fbo_ids if want_ids else self._fbo  # the body ids only when asked for
        # the water where no surface is: the colour cleared to, range 0 (a pixel keeps it where
        # nothing is drawn, as a full-screen background at the far plane would, without its pass)
        water_rgb = tuple(float(v) for v in water["background"])
        models = self._begin(prog, view, proj, eye_enu, fbo, (*water_rgb, 0.0))
        if want_ids:
            self._fbo_body.clear(0.0, 0.0, 0.0, 0.0)  # body id + 1 = 0: water
            fbo.use()
        for key in ("c", "kd", "b_inf", "b"):
            self._set(prog, key, tuple(float(v) for v in water[key]))
        for key in ("sun", "lamp_power", "lamp_range"):
            self._set(prog, key, float(water[key]))
        self._mark("setup")
        for (_, vao, _, tex), m in zip(self._batches, models):
            if m is None:
                continue
            prog["model"].write(m)
            if tex is not None:
                tex.use(0)
            vao.render()  # llvmpipe transforms and bins the triangles on this thread
        self._mark("draw")
        if self.timings is not None:
            self.ctx.finish()  # (the readback waits for it anyway)
            self._mark("raster")  # llvmpipe's threads: rasterising and shading
        fbo.read_into(self._rgba, components=4, attachment=0, dtype="f4")
        ids = None
        if want_ids:
            fbo.read_into(self._ids, components=1, attachment=1, dtype="i4")
            ids = self._ids - 1
        self._mark("readback")
        return self._rgba, ids

    def geometry(self, view: Any, proj: Any, eye_enu: np.ndarray) -> np.ndarray:
        """Draw the geometry pass: float32 (h, w, 4) range [m] (0 where nothing), cos(incidence),
        reflectivity, body id + 1 (0: nothing). The array is reused by the next call."""
        with self.ctx:
            return self._geometry(view, proj, eye_enu)

    def _geometry(self, view: Any, proj: Any, eye_enu: np.ndarray) -> np.ndarray:
        prog = self._geometry_prog
        models = self._begin(prog, view, proj, eye_enu, self._fbo, (0.0, 0.0, 0.0, 0.0))
        for (_, _, vao, _), m in zip(self._batches, models):
            if m is None:
                continue
            prog["model"].write(m)
            vao.render()
        self._fbo.read_into(self._rgba, components=4, attachment=0, dtype="f4")
        return self._rgba

    def release(self) -> None:
        """Free the GL objects and the context."""
        if self.ctx is None:
            return
        try:
            self.ctx.release()
        finally:
            self.ctx = None


