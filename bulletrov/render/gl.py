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


#: side of the square cells [m] that static parts are merged by
CELL = 32.0
#: triangles culled together: a static batch's triangles in runs of this many (in their order), each
#: drawn when its bounding box meets the view
RUN = 32
#: [m] how far outside the view a run or a batch may lie and still be drawn (far more than rounding)
CULL_MARGIN = 0.05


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

    The static parts are merged in world coordinates per cell of :data:`CELL` metres (and texture),
    all of them in one vertex buffer: llvmpipe transforms every vertex of a draw on the calling thread,
    so their triangles are culled :data:`RUN` at a time against the view (over the default seabed
    about half of what the cells' spheres let through is left out), and the visible ranges of a stretch of cells are drawn by one
    multi-draw call, in the order of the cells and their triangles: the same triangles in the same
    order as drawing every cell whole, less those that could not touch a pixel, so the same image.
    Each moving link is one draw with its pose."""

    #: the camera pass's fragment shader (a benchmark swaps it to see what the shading costs)
    camera_fragment: str = _CAMERA_FRAGMENT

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
        self._camera_prog = ctx.program(vertex_shader=_VERTEX, fragment_shader=self.camera_fragment)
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
        fmt = ("3f 3f 2f 4f 2f", "in_pos", "in_normal", "in_uv", "in_color", "in_extra")
        geo_fmt = ("3f 3f 8x 16x 2f", "in_pos", "in_normal", "in_extra")

        def arrays(vbo: Any, ibo: Any) -> tuple[Any, Any]:
            return (ctx.vertex_array(self._camera_prog, [(vbo, *fmt)], index_buffer=ibo, index_element_size=4),
                    ctx.vertex_array(self._geometry_prog, [(vbo, *geo_fmt)], index_buffer=ibo, index_element_size=4))

        # the draws in the order of the batches: a step per moving link, one per stretch of static batches
        # of one texture (or none), whose triangles are culled RUN at a time and drawn by one call
        self._plan: list[tuple[str, Any, int, int]] = []  #: ("static", texture, first run, end) / ("moving", ...)
        self._moving: list[tuple[_Batch, Any, Any, Any]] = []  #: batch, camera and geometry arrays, texture
        centres, radii = [], []
        static_rows: list[np.ndarray] = []
        static_tris: list[np.ndarray] = []
        run_first, run_count, run_lo, run_hi = [], [], [], []
        n_static = n_indices = 0
        for batch in batches.values():
            verts = np.vstack(batch.meshes)
            tris = np.vstack(batch.indices).astype(np.uint32)
            tex = self._texture(batch.texture) if batch.texture else None
            if batch.body < 0:
                step = self._plan[-1] if self._plan else None
                if step is None or step[0] != "static" or (tex is not None and step[1] is not None and step[1] is not tex):
                    self._plan.append(("static", tex, len(run_first), len(run_first)))
                elif tex is not None:
                    self._plan[-1] = ("static", tex, step[2], step[3])
                corners = verts[tris, :3].astype(float).reshape(-1, 3)  # the triangles' corners in order
                starts = np.arange(0, len(tris), RUN)
                run_lo.append(np.minimum.reduceat(corners, 3 * starts, axis=0))
                run_hi.append(np.maximum.reduceat(corners, 3 * starts, axis=0))
                run_first += list(n_indices + 3 * starts)
                run_count += list(3 * np.minimum(RUN, len(tris) - starts))
                static_rows.append(verts)
                static_tris.append(tris + n_static)
                n_static += len(verts)
                n_indices += 3 * len(tris)
                kind, tex_, first, _ = self._plan[-1]
                self._plan[-1] = (kind, tex_, first, len(run_first))
            else:
                vbo = ctx.buffer(np.ascontiguousarray(verts).tobytes())
                cam, geo = arrays(vbo, ctx.buffer(np.ascontiguousarray(tris).tobytes()))
                lo, hi = verts[:, :3].min(axis=0), verts[:, :3].max(axis=0)
                centre = 0.5 * (lo + hi)
                centres.append(centre.astype(float))
                radii.append(float(np.linalg.norm(verts[:, :3] - centre, axis=1).max()))
                self._plan.append(("moving", None, len(self._moving), len(self._moving) + 1))
                self._moving.append((batch, cam, geo, tex))
            batch.meshes, batch.indices = [], []
        self._static: tuple[Any, Any] | None = None
        if static_rows:
            self._static = arrays(ctx.buffer(np.ascontiguousarray(np.vstack(static_rows)).tobytes()),
                                  ctx.buffer(np.ascontiguousarray(np.vstack(static_tris)).tobytes()))
        self._run_first = np.array(run_first, dtype=np.int64)
        self._run_count = np.array(run_count, dtype=np.int64)
        lo = np.vstack(run_lo) if run_lo else np.zeros((0, 3))
        hi = np.vstack(run_hi) if run_hi else np.zeros((0, 3))
        self._run_centre, self._run_half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        # glMultiDrawElementsIndirect (OpenGL 4.3, llvmpipe has it): the visible ranges of a step in one call
        self._indirect = ctx.buffer(reserve=max(1, len(run_first)) * 20) if ctx.version_code >= 430 else None
        self._local_centres = np.array(centres).reshape(-1, 3)
        self._centres = self._local_centres.copy()
        self._radii = np.array(radii, dtype=float)
        self._drawn = np.array([self.hide_body is None or b.body != self.hide_body for b, _, _, _ in self._moving],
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
        """Column-major model matrices of the moving batches now."""
        out = []
        for i, (b, _, _, _) in enumerate(self._moving):
            world = self.scene.link_pose(b.body, b.link)
            out.append(np.ascontiguousarray(world.T, dtype=np.float32).tobytes())
            self._centres[i] = world[:3, :3] @ self._local_centres[i] + world[:3, 3]
        return out

    def _cull(self, view: Any, proj: Any) -> tuple[np.ndarray, np.ndarray]:
        """(which runs of static triangles, which moving batches) meet the view frustum (the planes of
        the view-projection matrix): the runs' boxes and the batches' bounding spheres, with a margin
        of :data:`CULL_MARGIN`, so that what is left out could not have drawn a pixel."""
        vp = (np.asarray(proj, dtype=float).reshape(4, 4).T @ np.asarray(view, dtype=float).reshape(4, 4).T)
        planes = np.array([vp[3] + vp[0], vp[3] - vp[0], vp[3] + vp[1], vp[3] - vp[1], vp[3] + vp[2], vp[3] - vp[2]])
        planes /= np.linalg.norm(planes[:, :3], axis=1, keepdims=True)
        dist = self._run_centre @ planes[:, :3].T + planes[:, 3]
        runs = np.all(dist >= -(self._run_half @ np.abs(planes[:, :3]).T) - CULL_MARGIN, axis=1)
        dist = self._centres @ planes[:, :3].T + planes[:, 3]
        moving = np.all(dist >= -self._radii[:, None] - CULL_MARGIN, axis=1) & self._drawn
        return runs, moving

    def _draw(self, prog: Any, view: Any, proj: Any, camera: bool) -> None:
        """Every step of the plan in order: of each static step its visible runs (contiguous ones
        merged), each visible moving batch with its pose."""
        models = self._models()
        runs, moving = self._cull(view, proj)
        self._mark("setup")
        which = 0 if camera else 1
        for kind, tex, i0, i1 in self._plan:
            if kind == "moving":
                if not moving[i0]:
                    continue
                _, cam, geo, mtex = self._moving[i0]
                prog["model"].write(models[i0])
                if camera and mtex is not None:
                    mtex.use(0)
                (cam if camera else geo).render()  # llvmpipe transforms and bins the triangles on this thread
                continue
            sel = np.flatnonzero(runs[i0:i1]) + i0
            if not sel.size:
                continue
            first, count = self._run_first[sel], self._run_count[sel]
            cut = np.flatnonzero(first[1:] != first[:-1] + count[:-1]) + 1  # where a range ends
            starts, ends = np.r_[0, cut], np.r_[cut, len(sel)] - 1
            first, count = first[starts], first[ends] + count[ends] - first[starts]
            prog["model"].write(self._identity)
            if camera and tex is not None:
                tex.use(0)
            vao = self._static[which]  # type: ignore[index]
            if self._indirect is not None:
                cmds = np.zeros((len(first), 5), dtype=np.uint32)  # count, instances, first index, base vertex, base instance
                cmds[:, 0], cmds[:, 1], cmds[:, 2] = count, 1, first
                self._indirect.write(cmds.tobytes())
                vao.render_indirect(self._indirect, count=len(first))
            else:
                for f, c in zip(first.tolist(), count.tolist()):
                    vao.render(vertices=c, first=f)
        self._mark("draw")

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
               clear: tuple[float, float, float, float]) -> None:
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
        self._begin(prog, view, proj, eye_enu, fbo, (*water_rgb, 0.0))
        if want_ids:
            self._fbo_body.clear(0.0, 0.0, 0.0, 0.0)  # body id + 1 = 0: water
            fbo.use()
        for key in ("c", "kd", "b_inf", "b"):
            self._set(prog, key, tuple(float(v) for v in water[key]))
        for key in ("sun", "lamp_power", "lamp_range"):
            self._set(prog, key, float(water[key]))
        self._draw(prog, view, proj, camera=True)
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
        self._begin(prog, view, proj, eye_enu, self._fbo, (0.0, 0.0, 0.0, 0.0))
        self._draw(prog, view, proj, camera=False)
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


