"""Rendering for cameras and sonars: a rasteriser scene (moderngl on a headless EGL context) built from
the Bullet world, PyBullet's TinyRenderer as the fallback, and the meshes both draw from."""
