"""The rasteriser: moderngl on a headless EGL context (a GPU where there is one, Mesa's llvmpipe on a
CPU), drawing a :class:`~bulletrov.render.scene.Scene` with PyBullet's view and projection matrices.

Two passes share the scene's buffers:

* :meth:`GLRenderer.camera`: the underwater appearance of :mod:`bulletrov.sensors.underwater` per
  fragment (surface colour lit as TinyRenderer lights it, sunlight attenuated with depth, the lamps'
  falloff, beam attenuation, sun and lamp backscatter), the range [m] from the eye, the body id.
* :meth:`GLRenderer.geometry`: range [m], cosine of the incidence angle and acoustic reflectivity per
  pixel, for the sonar.

The image is drawn upside down (the projection's y negated), so that rows read back top row first.
"""

from __future__ import annotations

import math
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
out vec3 v_world;
out vec3 v_normal;
out vec2 v_uv;
void main() {
    vec4 w = model * vec4(in_pos, 1.0);
    v_world = w.xyz;
    v_normal = mat3(model) * in_normal;
    v_uv = in_uv;
    gl_Position = proj * view * w;
}
"""

_CAMERA_FRAGMENT = """
#version 330
uniform vec3 eye;
uniform vec4 color;
uniform sampler2D tex;
uniform bool textured;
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
uniform int body;
in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
layout(location = 0) out vec4 out_radiance;   // rgb radiance before exposure, a: range [m]
layout(location = 1) out int out_body;         // body id + 1 (0: water)
void main() {
    vec3 n = normalize(v_normal);
    float r = length(v_world - eye);
    vec3 albedo = color.rgb;
    if (textured) albedo *= texture(tex, v_uv).rgb;
    vec3 J = albedo * (ambient + diffuse * max(dot(n, light_dir), 0.0));
    float z = max(-v_world.z, 0.0);
    float lamp = lamp_power / (1.0 + (r / lamp_range) * (r / lamp_range));
    float r_lamp = min(r, 2.0 * lamp_range);
    vec3 trans = exp(-c * r);
    vec3 irr = sun * exp(-kd * z) + lamp * trans;
    vec3 back = 0.05 * lamp_power * b * (vec3(1.0) - exp(-2.0 * c * r_lamp)) / (2.0 * c);
    out_radiance = vec4(J * irr * trans + b_inf * (vec3(1.0) - trans) + back, r);
    out_body = body + 1;
}
"""

_GEOMETRY_FRAGMENT = """
#version 330
uniform vec3 eye;
uniform float reflectivity;
uniform int body;
in vec3 v_world;
in vec3 v_normal;
layout(location = 0) out vec4 out_geometry;   // range [m], cos(incidence), reflectivity, body id + 1
void main() {
    vec3 d = v_world - eye;
    float r = length(d);
    float cosi = abs(dot(normalize(v_normal), d / r));
    out_geometry = vec4(r, cosi, reflectivity, float(body + 1));
}
"""

# the water where no surface is: a full-screen triangle at the far plane, drawn last
_BACKGROUND_VERTEX = """
#version 330
void main() {
    vec2 p = vec2(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0);
    gl_Position = vec4(p, 1.0, 1.0);
}
"""

_BACKGROUND_FRAGMENT = """
#version 330
uniform vec3 water;
layout(location = 0) out vec4 out_radiance;
layout(location = 1) out int out_body;
void main() {
    out_radiance = vec4(water, 0.0);
    out_body = 0;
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


class GLRenderer:
    """Draws one :class:`Scene` into off-screen images of one size (see the module docstring)."""

    def __init__(self, scene: Scene, width: int, height: int, ctx: Any = None) -> None:
        import moderngl

        self.mgl = moderngl
        self.ctx = ctx if ctx is not None else create_context()
        self.scene = scene
        self.width, self.height = int(width), int(height)
        ctx = self.ctx
        self._camera_prog = ctx.program(vertex_shader=_VERTEX, fragment_shader=_CAMERA_FRAGMENT)
        self._geometry_prog = ctx.program(vertex_shader=_VERTEX, fragment_shader=_GEOMETRY_FRAGMENT)
        self._background_prog = ctx.program(vertex_shader=_BACKGROUND_VERTEX, fragment_shader=_BACKGROUND_FRAGMENT)
        self._background = ctx.vertex_array(self._background_prog, [])
        self._textures: dict[str, Any] = {}
        self._buffers: list[Any] = []
        self._parts: list[tuple[Part, Any, Any, Any]] = []  # (part, camera vao, geometry vao, texture)
        for part in scene.parts:
            vbo = ctx.buffer(part.mesh.interleaved().tobytes())
            ibo = ctx.buffer(part.mesh.indices.tobytes())
            self._buffers += [vbo, ibo]
            cam = ctx.vertex_array(self._camera_prog, [(vbo, "3f 3f 2f", "in_pos", "in_normal", "in_uv")],
                                   index_buffer=ibo, index_element_size=4)
            geo = ctx.vertex_array(self._geometry_prog, [(vbo, "3f 3f 8x", "in_pos", "in_normal")],
                                   index_buffer=ibo, index_element_size=4)
            self._parts.append((part, cam, geo, self._texture(part.texture) if part.texture else None))
        self._static_models: dict[int, bytes] = {}
        self._worlds: list[np.ndarray] = [np.eye(4)] * len(self._parts)  # model matrices of the last frame
        self._radii = np.array([p.bounds[1] for p, _, _, _ in self._parts], dtype=float)
        self._centres: np.ndarray | None = None
        self._dynamic = [i for i, (p, _, _, _) in enumerate(self._parts) if not p.static]
        size = (self.width, self.height)
        self._radiance = ctx.texture(size, 4, dtype="f4")
        self._body = ctx.texture(size, 1, dtype="i4")
        self._depth = ctx.depth_renderbuffer(size)
        self._fbo = ctx.framebuffer(color_attachments=[self._radiance, self._body], depth_attachment=self._depth)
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
            tex.filter = (self.mgl.LINEAR_MIPMAP_LINEAR, self.mgl.LINEAR)
            self._textures[path] = tex
        return tex

    def _models(self) -> list[bytes]:
        """Column-major model matrices of every part now (static ones computed once)."""
        out = []
        dynamic: dict[tuple[int, int], np.ndarray] = {}
        for i, (part, _, _, _) in enumerate(self._parts):
            m = self._static_models.get(i)
            if m is None:
                key = (part.body, part.link)
                if not part.static and key in dynamic:
                    world = dynamic[key] @ part.local
                else:
                    world = self.scene.pose(part)
                    if not part.static:
                        dynamic[key] = world @ np.linalg.inv(part.local)
                m = np.ascontiguousarray(world.T, dtype=np.float32).tobytes()
                self._worlds[i] = world
                if part.static:
                    self._static_models[i] = m
            out.append(m)
        return out

    def _visible(self, view: Any, proj: Any) -> np.ndarray:
        """Which parts' bounding spheres meet the view frustum (planes of the view-projection matrix)."""
        vp = (np.asarray(proj, dtype=float).reshape(4, 4).T @ np.asarray(view, dtype=float).reshape(4, 4).T)
        planes = np.array([vp[3] + vp[0], vp[3] - vp[0], vp[3] + vp[1], vp[3] - vp[1], vp[3] + vp[2], vp[3] - vp[2]])
        planes /= np.linalg.norm(planes[:, :3], axis=1, keepdims=True)
        if self._centres is None:
            self._centres = np.array([w[:3, :3] @ p.bounds[0] + w[:3, 3] for (p, _, _, _), w in
                                      zip(self._parts, self._worlds)]).reshape(-1, 3)
        for i in self._dynamic:
            w = self._worlds[i]
            self._centres[i] = w[:3, :3] @ self._parts[i][0].bounds[0] + w[:3, 3]
        dist = self._centres @ planes[:, :3].T + planes[:, 3]
        return np.all(dist >= -self._radii[:, None], axis=1)

    def _begin(self, prog: Any, view: Any, proj: Any, eye: np.ndarray) -> list[bytes]:
        self._fbo.use()
        self.ctx.viewport = (0, 0, self.width, self.height)
        self._fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        self.ctx.enable(self.mgl.DEPTH_TEST)
        self.ctx.disable(self.mgl.CULL_FACE)
        self.ctx.depth_func = "<"
        prog["proj"].write(_flip_y(proj).tobytes())
        prog["view"].write(np.asarray(view, dtype=np.float32).tobytes())
        prog["eye"].value = tuple(float(v) for v in eye)
        models = self._models()
        visible = self._visible(view, proj)
        return [m if v else None for m, v in zip(models, visible)]

    def camera(self, view: Any, proj: Any, eye_enu: np.ndarray, water: dict[str, Any],
               want_ids: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
        """Draw the camera pass. ``water``: c, kd, b_inf, b (3 each), sun, lamp_power, lamp_range and
        ``background`` (the colour where no surface is). Returns (float32 (h, w, 4): radiance RGB before
        exposure and range [m] (0 where nothing), body id per pixel (-1: water) or None); the arrays are
        reused by the next call."""
        prog = self._camera_prog
        models = self._begin(prog, view, proj, eye_enu)
        for key in ("c", "kd", "b_inf", "b"):
            prog[key].value = tuple(float(v) for v in water[key])
        for key in ("sun", "lamp_power", "lamp_range"):
            prog[key].value = float(water[key])
        prog["light_dir"].value = tuple(np.asarray(LIGHT_DIRECTION) / np.linalg.norm(LIGHT_DIRECTION))
        prog["ambient"].value = AMBIENT
        prog["diffuse"].value = DIFFUSE
        prog["tex"].value = 0
        for (part, vao, _, tex), m in zip(self._parts, models):
            if m is None:
                continue
            prog["model"].write(m)
            prog["color"].value = tuple(float(v) for v in part.rgba)
            prog["body"].value = int(part.body)
            prog["textured"].value = tex is not None
            if tex is not None:
                tex.use(0)
            vao.render()
        self.ctx.depth_func = "<="
        self._background_prog["water"].value = tuple(float(v) for v in water["background"])
        self._background.render(vertices=3)
        self._fbo.read_into(self._rgba, components=4, attachment=0, dtype="f4")
        ids = None
        if want_ids:
            self._fbo.read_into(self._ids, components=1, attachment=1, dtype="i4")
            ids = self._ids - 1
        return self._rgba, ids

    def geometry(self, view: Any, proj: Any, eye_enu: np.ndarray) -> np.ndarray:
        """Draw the geometry pass: float32 (h, w, 4) range [m] (0 where nothing), cos(incidence),
        reflectivity, body id + 1 (0: nothing). The array is reused by the next call."""
        prog = self._geometry_prog
        models = self._begin(prog, view, proj, eye_enu)
        for (part, _, vao, _), m in zip(self._parts, models):
            if m is None:
                continue
            prog["model"].write(m)
            prog["reflectivity"].value = float(part.reflectivity)
            prog["body"].value = int(part.body)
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


