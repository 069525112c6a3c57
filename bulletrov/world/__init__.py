"""Worlds: seabed terrain and obstacles (config, pure terrain queries, PyBullet glue)."""
