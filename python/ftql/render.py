"""Gymnasium's render modes on the ftql envs, drawn by Gymnasium's own renderer.

An ftql env keeps its state in the library's terms (``env.state``, ``env.s``); Gymnasium's env
of the same id draws a frame from its state attributes alone. So a frame is Gymnasium's
renderer handed the ftql env's state: pixel for pixel Gymnasium's frame for the same state, with
nothing redrawn here. Gymnasium's renderer needs pygame for ``"rgb_array"`` and ``"human"``
(``pip install "ftql[render]"``, as ``gymnasium[classic-control]`` installs it); ``"ansi"``,
for the toy-text tasks, needs nothing.
"""

from __future__ import annotations

from typing import Any, Callable, Optional

import gymnasium as gym
from gymnasium.envs.registration import load_env_creator

from . import _registry

# The render modes of Gymnasium's classic-control and toy-text envs.
CLASSIC_MODES = ["human", "rgb_array"]
TOY_TEXT_MODES = ["human", "ansi", "rgb_array"]


def gymnasium_spec(task: str) -> Optional[gym.envs.registration.EnvSpec]:
    """Gymnasium's registration of the task's id, ``None`` when Gymnasium has none (a task of
    the library only: it renders nothing)."""
    try:
        return gym.spec(_registry.INFO[task]["gym_id"])
    except gym.error.Error:
        return None


def check_mode(env: gym.Env, render_mode: Optional[str]) -> None:
    """``ValueError`` unless ``render_mode`` is ``None`` or one of the env's modes."""
    modes = env.metadata["render_modes"]
    if render_mode is not None and render_mode not in modes:
        allowed = ", ".join(map(repr, modes + [None]))
        raise ValueError(f"render_mode={render_mode!r} is not a render mode of ftql.{type(env).__name__}: "
                         f"allowed are {allowed}")


class View:
    """Gymnasium's env of the task, made on the first frame, that draws the ftql env's frames.

    ``sync(view)`` copies the ftql env's state onto Gymnasium's env before each frame (each
    class gives its own: the attributes Gymnasium's ``render`` reads)."""

    def __init__(self, task: str, render_mode: str, sync: Callable[[Any], None]):
        self._task, self._mode, self._sync = task, render_mode, sync
        self._env: Optional[gym.Env] = None

    def frame(self):
        if self._env is None:
            spec = gymnasium_spec(self._task)
            self._env = load_env_creator(spec.entry_point)(render_mode=self._mode, **spec.kwargs)
            # Gymnasium's render names the env by its spec in its warnings.
            self._env.spec = spec
        self._sync(self._env)
        return self._env.render()

    def __getstate__(self) -> dict:
        # Gymnasium's env holds pygame's window and surfaces, which do not copy: a copy makes its
        # own on its first frame (every frame is drawn from the ftql env's state alone).
        return {**self.__dict__, "_env": None}

    def close(self) -> None:
        if self._env is not None:
            self._env.close()
            self._env = None
