"""The vector environments: many sub-envs on ftql's batch engine, with Gymnasium 1.x's vector
conventions (``exact`` equals ``SyncVectorEnv``; ``fast`` runs SIMD lanes)."""

from __future__ import annotations

from typing import Any, Optional

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import VectorEnv
from gymnasium.envs.classic_control import utils as classic_control_utils
from gymnasium.vector.utils import batch_space

from . import _core
from .envs import AcrobotEnv, CartPoleEnv, _check_seed, _observation_space, _reset_bounds

def _actions(actions, num_envs: int, what: str) -> np.ndarray:
    """One action per sub-env as a contiguous int64 array (``ValueError`` on another shape or a
    non-integer dtype; ``what`` says what the actions must be)."""
    a = np.asarray(actions)
    if a.shape != (num_envs,):
        raise ValueError(f"actions must have shape ({num_envs},), got {a.shape}")
    if a.dtype != np.int64:
        if not np.issubdtype(a.dtype, np.integer):
            raise ValueError(f"actions must be {what}, got dtype {a.dtype}")
        a = a.astype(np.int64)
    return np.ascontiguousarray(a)


def _vector_args(num_envs, mode, autoreset_mode, render_mode, max_episode_steps):
    """Check a vector env's arguments (``ValueError`` naming the bad one); the autoreset mode."""
    if not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
        raise ValueError(f"num_envs must be a positive int, got {num_envs!r}")
    if mode not in ("exact", "fast"):
        raise ValueError(f"mode must be 'exact' or 'fast', got {mode!r}")
    names = {"next_step": "NextStep", "same_step": "SameStep"}
    try:
        am = gym.vector.AutoresetMode(names.get(autoreset_mode, autoreset_mode))
    except ValueError:
        am = None
    if am not in (gym.vector.AutoresetMode.NEXT_STEP, gym.vector.AutoresetMode.SAME_STEP):
        raise ValueError(
            f"autoreset_mode must be AutoresetMode.NEXT_STEP or SAME_STEP ('next_step', 'same_step'), got {autoreset_mode!r}"
        )
    if render_mode is not None:
        raise ValueError(f"render_mode={render_mode!r} is not supported (use None)")
    if not isinstance(max_episode_steps, (int, np.integer)) or max_episode_steps < 1:
        raise ValueError(f"max_episode_steps must be a positive int, got {max_episode_steps!r}")
    return am


def _final_infos(num_envs: int, final_obs, ended) -> dict:
    """Gymnasium's same-step ``infos``: ``final_obs`` and ``final_info`` with their masks."""
    fo = np.empty(num_envs, dtype=object)
    fi = np.empty(num_envs, dtype=object)
    for i in np.flatnonzero(ended):
        fo[i] = final_obs[i].copy()
        fi[i] = {}
    return {"final_obs": fo, "_final_obs": ended.copy(), "final_info": fi, "_final_info": ended.copy()}


class MountainCarVectorEnv(VectorEnv):
    """``num_envs`` MountainCar-v0 on ftql's batch engine, with Gymnasium 1.x's conventions.

    - ``mode="exact"``: the C library's cos, car by car; with the same seed and actions it equals
      ``gymnasium.vector.SyncVectorEnv`` of ``gymnasium.make("MountainCar-v0")`` in every
      observation, reward and flag, autoreset steps included;
    - ``mode="fast"``: the engine's polynomial cos on SIMD lanes, within 1e-12 of exact per step.

    ``autoreset_mode`` is ``"next_step"`` (Gymnasium's default) or ``"same_step"`` (the final
    observation goes to ``infos["final_obs"]`` with the mask ``infos["_final_obs"]``). With
    ``copy=False`` (as Gymnasium's vector envs take it) ``step`` returns the env's own arrays, which
    the next step overwrites: no allocation per call. The GIL is released while the cars step.
    """

    metadata = {"render_modes": [], "autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int,
        mode: str = "exact",
        autoreset_mode: Any = "next_step",
        goal_velocity: float = 0,
        max_episode_steps: int = 200,
        render_mode: Optional[str] = None,
        copy: bool = True,
    ):
        am = _vector_args(num_envs, mode, autoreset_mode, render_mode, max_episode_steps)
        self.num_envs = int(num_envs)
        self.mode = mode
        self.copy = bool(copy)
        self.render_mode = None
        self.metadata = dict(self.metadata, autoreset_mode=am)
        self._same_step = am == gym.vector.AutoresetMode.SAME_STEP
        self._core = _core.VectorCore(
            self.num_envs, mode == "fast", self._same_step, float(goal_velocity), int(max_episode_steps)
        )
        self.single_observation_space = _observation_space("mountaincar")
        self.single_action_space = spaces.Discrete(3)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._np_random = None

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        if seed is not None and (not isinstance(seed, (int, np.integer)) or seed < 0):
            raise ValueError(f"seed must be a non-negative int, got {seed!r}")
        if seed is not None:
            self._np_random, _ = gym.utils.seeding.np_random(int(seed))
        low, high = (None, None) if options is None else _reset_bounds(options)
        obs = self._core.reset(None if seed is None else int(seed), low, high)
        return obs, {}

    def step(self, actions):
        a = _actions(actions, self.num_envs, "integers 0, 1, 2")
        obs, rewards, terminated, truncated, final_obs, ended = self._core.step(a, self.copy)
        infos = _final_infos(self.num_envs, final_obs, ended) if self._same_step and ended.any() else {}
        return obs, rewards, terminated, truncated, infos

    def close_extras(self, **kwargs):
        self._core = None


class _ClassicVectorEnv(VectorEnv):
    """CartPole-v1 or Acrobot-v1 on ftql's vector core, with Gymnasium 1.x's conventions (see
    :class:`CartPoleVectorEnv`)."""

    _env = ""
    _single: type = gym.Env
    metadata = {"render_modes": [], "autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int, mode: str = "exact", autoreset_mode: Any = "next_step",
                 max_episode_steps: int = 500, render_mode: Optional[str] = None, copy: bool = True):
        am = _vector_args(num_envs, mode, autoreset_mode, render_mode, max_episode_steps)
        self.num_envs = int(num_envs)
        self.mode = mode
        self.copy = bool(copy)
        self.render_mode = None
        self.metadata = dict(self.metadata, autoreset_mode=am)
        self._same_step = am == gym.vector.AutoresetMode.SAME_STEP
        self._core = _core.ClassicVectorCore(self._env, self.num_envs, mode == "fast", self._same_step,
                                             int(max_episode_steps))
        one = self._single()
        self.single_observation_space = one.observation_space
        self.single_action_space = one.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._bound = self._single._RESET_BOUND
        self._np_random = None

    def _fix_resets(self, obs, rows) -> None:
        """Hook for the rows whose observation is a reset's (Acrobot's numpy float32 trig)."""

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        _check_seed(seed)
        if seed is not None:
            self._np_random, _ = gym.utils.seeding.np_random(int(seed))
        low, high = (None, None) if options is None else classic_control_utils.maybe_parse_reset_bounds(
            options, -self._bound, self._bound)
        obs = self._core.reset(None if seed is None else int(seed), low, high)
        self._fix_resets(obs, np.ones(self.num_envs, dtype=bool))
        return obs, {}

    def step(self, actions):
        a = _actions(actions, self.num_envs, "integers")
        obs, rewards, terminated, truncated, final_obs, ended, reset = self._core.step(a)
        if reset.any():
            self._fix_resets(obs, reset)
        infos = _final_infos(self.num_envs, final_obs, ended) if self._same_step and ended.any() else {}
        return obs, rewards, terminated, truncated, infos

    def close_extras(self, **kwargs):
        self._core = None


class CartPoleVectorEnv(_ClassicVectorEnv):
    """``num_envs`` CartPole-v1 on ftql's vector core, with Gymnasium 1.x's conventions.

    - ``mode="exact"``: the C library's sin and cos, sub-env by sub-env; with the same seed and
      actions it equals ``gymnasium.vector.SyncVectorEnv`` of ``gymnasium.make("CartPole-v1")`` in
      every observation, reward and flag, autoreset steps included;
    - ``mode="fast"``: blocks of 8 sub-envs on SIMD lanes with the engine's polynomial sin and cos
      (within 1e-12 of the C library's), the resets as exact.

    ``autoreset_mode`` is ``"next_step"`` (Gymnasium's default) or ``"same_step"``. ``reset(seed=s)``
    seeds sub-env ``i`` with ``s + i``, as ``SyncVectorEnv`` does. The GIL is released while the
    sub-envs step. Also ``gymnasium.make_vec("ftql/CartPole-v1", num_envs, vectorization_mode=
    "vector_entry_point")``.
    """

    _env = "cartpole"
    _single = CartPoleEnv


class AcrobotVectorEnv(_ClassicVectorEnv):
    """``num_envs`` Acrobot-v1 on ftql's vector core, as :class:`CartPoleVectorEnv` for
    ``gymnasium.make("Acrobot-v1")``. A reset's observation is computed here with numpy's float32
    cos and sin of the float32 start state, as Gymnasium's ``_get_ob`` computes it (numpy's float32
    trig is not the correctly rounded one the library would give, in about 1 input in 10^5)."""

    _env = "acrobot"
    _single = AcrobotEnv

    def _fix_resets(self, obs, rows) -> None:
        s = self._core.states()[rows].astype(np.float32)
        obs[rows, 0] = np.cos(s[:, 0])
        obs[rows, 1] = np.sin(s[:, 0])
        obs[rows, 2] = np.cos(s[:, 1])
        obs[rows, 3] = np.sin(s[:, 1])
