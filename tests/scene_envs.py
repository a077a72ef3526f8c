"""Envs that play one hand-made scene, as a scene file would: their observation space bounds the scene's own
obstacles, however wide (``reset(options={"scene": ...})`` refuses obstacles wider than the env's space)."""

from __future__ import annotations

from typing import Any

from dovs_gym.env import DynamicObstaclesEnv
from dovs_gym.scenarios import Scene
from dovs_gym.scenes import scene_to_mapping


def scene_env(scene: Scene, **kwargs: Any) -> DynamicObstaclesEnv:
    """Return the env of the one-scene suite ``scene`` (every reset plays it), made with ``kwargs``."""
    return DynamicObstaclesEnv(scenario={"scenes": [scene_to_mapping(scene)]}, **kwargs)
