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
from .toy_text import CliffWalkingEnv, FrozenLakeEnv, TaxiEnv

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


class _ToyTextVectorEnv(VectorEnv):
    """A toy-text task on ftql's vector core, with Gymnasium 1.x's conventions (see
    :class:`FrozenLakeVectorEnv`)."""

    _single: type = gym.Env
    _limit: Optional[int] = None
    metadata = {"render_modes": [], "autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int, mode: str = "exact", autoreset_mode: Any = "next_step",
                 max_episode_steps: Optional[int] = None, render_mode: Optional[str] = None, **kwargs):
        one = self._single(**kwargs)  # checks the task's keyword arguments
        limit = self._default_limit(kwargs) if max_episode_steps is None else max_episode_steps
        if limit is None:  # no time limit (CliffWalking's registration has none): the core's largest
            limit = 2**32 - 1
        am = _vector_args(num_envs, mode, autoreset_mode, render_mode, limit)
        self.num_envs = int(num_envs)
        self.mode = mode
        self.render_mode = None
        self.metadata = dict(self.metadata, autoreset_mode=am)
        self._same_step = am == gym.vector.AutoresetMode.SAME_STEP
        self._core = _core.ToyVectorCore(one._core_name, self._core_params(one), self.num_envs, mode == "fast",
                                         self._same_step, int(limit))
        self._reset_prob = one._reset_prob
        self.single_observation_space = one.observation_space
        self.single_action_space = one.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._np_random = None

    def _default_limit(self, kwargs) -> Optional[int]:
        return self._limit

    def _core_params(self, one) -> dict:
        """The task's parameters for the Rust core, by the library's names."""
        return one._params

    def _extra(self, obs: np.ndarray) -> dict:
        """Infos beyond ``prob`` for the sub-envs in states ``obs`` (Taxi's ``action_mask``)."""
        return {}

    def _infos(self, obs, probs, first_is_reset: bool) -> dict:
        """``SyncVectorEnv``'s batched infos when every sub-env reports ``prob`` (and the extras):
        ``_add_info`` types the array after sub-env 0's value, which after a reset is the
        ``int`` 1 on FrozenLake and CliffWalking (so the other sub-envs' probabilities are cut
        to ints as Gymnasium cuts them)."""
        dtype = type(self._reset_prob) if first_is_reset else float
        n = self.num_envs
        infos = {"prob": probs.astype(dtype), "_prob": np.ones(n, dtype=np.bool_)}
        for k, v in self._extra(obs).items():
            infos[k], infos["_" + k] = v, np.ones(n, dtype=np.bool_)
        return infos

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        _check_seed(seed)
        if seed is not None:
            self._np_random, _ = gym.utils.seeding.np_random(int(seed))
        obs, probs = self._core.reset(None if seed is None else int(seed))
        return obs, self._infos(obs, probs, True)

    def step(self, actions):
        a = _actions(actions, self.num_envs, f"integers 0..{self.single_action_space.n - 1}")
        obs, rewards, terminated, truncated, reset, probs, final_obs, final_probs, ended = self._core.step(a)
        if self._same_step and ended.any():
            # Sub-env 0's keys come first, as SyncVectorEnv adds them.
            fo = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(ended):
                fo[i] = int(final_obs[i])
            fi = {"prob": np.where(ended, final_probs, 0.0), "_prob": ended.copy()}
            for k, v in self._extra(final_obs).items():
                fi[k] = np.where(ended.reshape((-1,) + (1,) * (v.ndim - 1)), v, 0).astype(v.dtype)
                fi["_" + k] = ended.copy()
            final = {"final_obs": fo, "_final_obs": ended.copy(), "final_info": fi, "_final_info": ended.copy()}
            rest = self._infos(obs, probs, bool(reset[0]))
            infos = {**final, **rest} if ended[0] else {**rest, **final}
        else:
            infos = self._infos(obs, probs, bool(reset[0]))
        return obs, rewards, terminated, truncated, infos

    def close_extras(self, **kwargs):
        self._core = None


class FrozenLakeVectorEnv(_ToyTextVectorEnv):
    """``num_envs`` FrozenLake-v1 (``map_name="8x8"``: FrozenLake8x8-v1) on ftql's vector core,
    with Gymnasium 1.x's conventions.

    - ``mode="exact"``: sub-env by sub-env, each with its own numpy PCG64 (sub-env ``i`` seeded
      ``seed + i``, as ``SyncVectorEnv`` seeds them); with the same seed and actions it equals
      ``gymnasium.vector.SyncVectorEnv`` of ``gymnasium.make("FrozenLake-v1", ...)`` in every
      observation, reward, flag and info, autoresets included;
    - ``mode="fast"``: blocks of 8 sub-envs stepped on SIMD lanes through the model's table, with
      the same draws: the same numbers as ``exact`` (the toy-text step has no approximation).

    The task's keyword arguments are the single env's (:class:`ftql.FrozenLakeEnv`).
    ``max_episode_steps`` defaults to Gymnasium's registration (100 on 4x4, 200 on 8x8).
    ``autoreset_mode`` is ``"next_step"`` or ``"same_step"``. Also
    ``gymnasium.make_vec("ftql/FrozenLake-v1", num_envs, vectorization_mode="vector_entry_point")``.
    """

    _single = FrozenLakeEnv

    def _default_limit(self, kwargs) -> Optional[int]:
        return 200 if kwargs.get("map_name", "4x4") == "8x8" else 100


class CliffWalkingVectorEnv(_ToyTextVectorEnv):
    """``num_envs`` CliffWalking-v1 (``is_slippery=True``: CliffWalkingSlippery-v1), as
    :class:`FrozenLakeVectorEnv`. Gymnasium registers no time limit for it, nor does this class
    unless ``max_episode_steps`` is given."""

    _single = CliffWalkingEnv


class TaxiVectorEnv(_ToyTextVectorEnv):
    """``num_envs`` Taxi-v4, as :class:`FrozenLakeVectorEnv`, with ``infos["action_mask"]``
    (``(num_envs, 6)`` int8). Time limit 200."""

    _single = TaxiEnv
    _limit = 200
    _masks: Optional[np.ndarray] = None

    def _core_params(self, one) -> dict:
        # The single env draws the fickleness in Python; the vector core draws it itself, with
        # the same numpy calls (the fast mode then steps sub-env by sub-env).
        return dict(one._params, fickle_passenger=float(one.fickle_passenger))

    def _extra(self, obs: np.ndarray) -> dict:
        if TaxiVectorEnv._masks is None:
            TaxiVectorEnv._masks = np.array([_core.taxi_action_mask(s) for s in range(500)], dtype=np.int8)
        return {"action_mask": TaxiVectorEnv._masks[np.asarray(obs, dtype=np.int64)]}
