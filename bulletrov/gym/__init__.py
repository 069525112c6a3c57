"""Gymnasium environments of bulletrov scenarios (the optional extra: ``pip install 'bulletrov[gym]'``).

Importing this package registers the environments of :data:`ENV_IDS` (``gymnasium.make`` also imports
it for an id written ``"bulletrov.gym:bulletrov/StationKeeping-v0"``). See ``docs/gymnasium.md``.
"""

from __future__ import annotations

try:
    import gymnasium
except ImportError:  # pragma: no cover - exercised by a subprocess test without gymnasium
    raise ImportError("bulletrov.gym needs gymnasium: pip install 'bulletrov[gym]'") from None

from bulletrov.gym.env import ScenarioEnv
from bulletrov.gym.policies import DPPolicy
from bulletrov.gym.tasks import STATE, TASKS, DepthHold, PathFollowing, StationKeeping, Task

__all__ = ["ScenarioEnv", "DPPolicy", "Task", "StationKeeping", "PathFollowing", "DepthHold", "STATE", "TASKS",
           "ENV_IDS", "register"]

ENTRY_POINT = "bulletrov.gym.env:ScenarioEnv"
#: ``gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")``: the batched engine's
VECTOR_ENTRY_POINT = "bulletrov.gym.vector:make_vector"
#: registered ids and their default arguments
ENV_IDS: dict[str, dict[str, object]] = {
    "bulletrov/ScenarioEnv-v0": {},
    "bulletrov/StationKeeping-v0": {"scenario": "dp_current", "task": "station_keeping"},
    "bulletrov/PathFollowing-v0": {"scenario": "lawnmower_current_los_b", "task": "path_following"},
    "bulletrov/DepthHold-v0": {"scenario": "dp_current", "task": "depth_hold", "task_kwargs": {"depth": 8.0}},
}


def register() -> None:
    """Register :data:`ENV_IDS` with gymnasium (done on import; again is harmless)."""
    for env_id, kwargs in ENV_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=ENTRY_POINT, vector_entry_point=VECTOR_ENTRY_POINT,
                               kwargs=dict(kwargs))


register()
