"""The vector environments: many sub-envs of any task of the registry on ftql's one vector core
(``ftql._core.VectorCore``, the library's ``VectorEnvs``), with Gymnasium 1.x's vector conventions
(``exact`` equals ``SyncVectorEnv``; ``fast`` runs SIMD lanes).

A vector env class vectorises a single env class (``_single``): it takes that class's keyword
arguments, spaces and task, and its default time limit is the task's registration.
"""

from __future__ import annotations

from typing import Any, Optional

import gymnasium as gym
import numpy as np
from gymnasium.envs.classic_control import utils as classic_control_utils
from gymnasium.vector import VectorEnv
from gymnasium.vector.utils import batch_space

from . import _core, _registry
from .envs import AcrobotEnv, CartPoleEnv, MountainCarEnv, _check_seed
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
    if max_episode_steps is not None and (not isinstance(max_episode_steps, (int, np.integer))
                                          or max_episode_steps < 1):
        raise ValueError(f"max_episode_steps must be a positive int or None, got {max_episode_steps!r}")
    return am


def _final_infos(num_envs: int, final_obs, ended) -> dict:
    """Gymnasium's same-step ``infos``: ``final_obs`` and ``final_info`` with their masks."""
    fo = np.empty(num_envs, dtype=object)
    fi = np.empty(num_envs, dtype=object)
    for i in np.flatnonzero(ended):
        fo[i] = final_obs[i].copy()
        fi[i] = {}
    return {"final_obs": fo, "_final_obs": ended.copy(), "final_info": fi, "_final_info": ended.copy()}


class _RegistryVectorEnv(VectorEnv):
    """``num_envs`` sub-envs of the single env ``_single`` on ftql's vector core, with Gymnasium
    1.x's conventions (see :class:`CartPoleVectorEnv`). Keyword arguments beyond the vector env's
    are the single env's."""

    _single: type = gym.Env
    # Whether `_fix_resets` does anything: the step skips looking for resets otherwise (a
    # reduction per call, which is much of a small vector env's time).
    _fixes_resets = False
    metadata = {"render_modes": [], "autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int, mode: str = "exact", autoreset_mode: Any = "next_step",
                 max_episode_steps: Optional[int] = None, render_mode: Optional[str] = None,
                 copy: bool = True, **kwargs):
        one = self._single(**kwargs)  # checks the task's keyword arguments
        if max_episode_steps is None:  # the registration's (None: no time limit, as CliffWalking's)
            max_episode_steps = _registry.INFO[one._task]["max_episode_steps"]
        am = _vector_args(num_envs, mode, autoreset_mode, render_mode, max_episode_steps)
        self.num_envs = int(num_envs)
        self._task = one._task
        self.mode = mode
        self.copy = bool(copy)
        self.render_mode = None
        self.metadata = dict(self.metadata, autoreset_mode=am)
        self._same_step = am == gym.vector.AutoresetMode.SAME_STEP
        self._core = _core.VectorCore(one._task, one._params, self.num_envs, mode == "fast", self._same_step,
                                      None if max_episode_steps is None else int(max_episode_steps))
        self._box = one._core.start_box
        self.single_observation_space = one.observation_space
        self.single_action_space = one.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._actions_are = f"integers 0..{self.single_action_space.n - 1}"
        self._np_random = None

    def _fix_resets(self, obs, rows) -> None:
        """Hook for the rows whose observation is a reset's (Acrobot's numpy float32 trig)."""

    def _reset_infos(self, obs) -> dict:
        return {}

    def _step_infos(self, obs, reset, final_obs, ended) -> dict:
        return _final_infos(self.num_envs, final_obs, ended) if self._same_step and ended.any() else {}

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        _check_seed(seed)
        if seed is not None:
            self._np_random, _ = gym.utils.seeding.np_random(int(seed))
        low = high = None
        if options is not None and self._box[0]:  # the reset box, Gymnasium's options low and high
            low, high = classic_control_utils.maybe_parse_reset_bounds(options, self._box[0][0], self._box[1][0])
        obs = self._core.reset(None if seed is None else int(seed), low, high)
        self._fix_resets(obs, np.ones(self.num_envs, dtype=bool))
        return obs, self._reset_infos(obs)

    def step(self, actions):
        a = _actions(actions, self.num_envs, self._actions_are)
        obs, rewards, terminated, truncated, reset, final_obs, ended = self._core.step(a, self.copy)
        if self._fixes_resets and reset.any():
            self._fix_resets(obs, reset)
        return obs, rewards, terminated, truncated, self._step_infos(obs, reset, final_obs, ended)

    def close_extras(self, **kwargs):
        self._core = None


class MountainCarVectorEnv(_RegistryVectorEnv):
    """``num_envs`` MountainCar-v0 on ftql's vector core, with Gymnasium 1.x's conventions.

    - ``mode="exact"``: the C library's cos, car by car; with the same seed and actions it equals
      ``gymnasium.vector.SyncVectorEnv`` of ``gymnasium.make("MountainCar-v0")`` in every
      observation, reward and flag, autoreset steps included;
    - ``mode="fast"``: the engine's polynomial cos on SIMD lanes, within 1e-12 of exact per step.

    ``autoreset_mode`` is ``"next_step"`` (Gymnasium's default) or ``"same_step"`` (the final
    observation goes to ``infos["final_obs"]`` with the mask ``infos["_final_obs"]``). With
    ``copy=False`` (as Gymnasium's vector envs take it) ``step`` returns the env's own arrays, which
    the next step overwrites: no allocation per call. The GIL is released while the cars step.
    ``max_episode_steps`` defaults to the registration's (200).
    """

    _single = MountainCarEnv

    def __init__(self, num_envs: int, mode: str = "exact", autoreset_mode: Any = "next_step",
                 goal_velocity: float = 0, max_episode_steps: Optional[int] = None,
                 render_mode: Optional[str] = None, copy: bool = True):
        super().__init__(num_envs, mode, autoreset_mode, max_episode_steps, render_mode, copy,
                         goal_velocity=goal_velocity)


class CartPoleVectorEnv(_RegistryVectorEnv):
    """``num_envs`` CartPole-v1 on ftql's vector core, with Gymnasium 1.x's conventions.

    - ``mode="exact"``: the C library's sin and cos, sub-env by sub-env; with the same seed and
      actions it equals ``gymnasium.vector.SyncVectorEnv`` of ``gymnasium.make("CartPole-v1")`` in
      every observation, reward and flag, autoreset steps included;
    - ``mode="fast"``: blocks of 8 sub-envs on SIMD lanes with the engine's polynomial sin and cos
      (within 1e-12 of the C library's), the resets as exact.

    ``autoreset_mode`` is ``"next_step"`` (Gymnasium's default) or ``"same_step"``. ``reset(seed=s)``
    seeds sub-env ``i`` with ``s + i``, as ``SyncVectorEnv`` does. The GIL is released while the
    sub-envs step. ``max_episode_steps`` defaults to the registration's (500). Also
    ``gymnasium.make_vec("ftql/CartPole-v1", num_envs, vectorization_mode="vector_entry_point")``.
    """

    _single = CartPoleEnv


class AcrobotVectorEnv(_RegistryVectorEnv):
    """``num_envs`` Acrobot-v1 on ftql's vector core, as :class:`CartPoleVectorEnv` for
    ``gymnasium.make("Acrobot-v1")``. A reset's observation is computed here with numpy's float32
    cos and sin of the float32 start state, as Gymnasium's ``_get_ob`` computes it (numpy's float32
    trig is not the correctly rounded one the library would give, in about 1 input in 10^5)."""

    _single = AcrobotEnv
    _fixes_resets = True

    def _fix_resets(self, obs, rows) -> None:
        s = self._core.states()[rows].astype(np.float32)
        obs[rows, 0] = np.cos(s[:, 0])
        obs[rows, 1] = np.sin(s[:, 0])
        obs[rows, 2] = np.cos(s[:, 1])
        obs[rows, 3] = np.sin(s[:, 1])


class _ToyTextVectorEnv(_RegistryVectorEnv):
    """A toy-text task on ftql's vector core, with Gymnasium 1.x's conventions and infos (see
    :class:`FrozenLakeVectorEnv`)."""

    def __init__(self, num_envs: int, mode: str = "exact", autoreset_mode: Any = "next_step",
                 max_episode_steps: Optional[int] = None, render_mode: Optional[str] = None,
                 copy: bool = True, **kwargs):
        super().__init__(num_envs, mode, autoreset_mode, max_episode_steps, render_mode, copy, **kwargs)
        self._reset_prob = self._single._reset_prob
        # info["prob"] is the state's component of that name (the library's toy-text state).
        self._prob = _registry.INFO[self._task]["state_names"].index("prob")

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

    def _reset_infos(self, obs) -> dict:
        return self._infos(obs, self._core.states()[:, self._prob], True)

    def _step_infos(self, obs, reset, final_obs, ended) -> dict:
        rest = self._infos(obs, self._core.states()[:, self._prob], bool(reset[0]))
        if not (self._same_step and ended.any()):
            return rest
        # Sub-env 0's keys come first, as SyncVectorEnv adds them.
        fo = np.full(self.num_envs, None, dtype=object)
        for i in np.flatnonzero(ended):
            fo[i] = int(final_obs[i])
        fi = {"prob": np.where(ended, self._core.final_states()[:, self._prob], 0.0), "_prob": ended.copy()}
        for k, v in self._extra(final_obs).items():
            fi[k] = np.where(ended.reshape((-1,) + (1,) * (v.ndim - 1)), v, 0).astype(v.dtype)
            fi["_" + k] = ended.copy()
        final = {"final_obs": fo, "_final_obs": ended.copy(), "final_info": fi, "_final_info": ended.copy()}
        return {**final, **rest} if ended[0] else {**rest, **final}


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


class CliffWalkingVectorEnv(_ToyTextVectorEnv):
    """``num_envs`` CliffWalking-v1 (``is_slippery=True``: CliffWalkingSlippery-v1), as
    :class:`FrozenLakeVectorEnv`. Gymnasium registers no time limit for it, nor does this class
    unless ``max_episode_steps`` is given."""

    _single = CliffWalkingEnv


class TaxiVectorEnv(_ToyTextVectorEnv):
    """``num_envs`` Taxi-v4, as :class:`FrozenLakeVectorEnv`, with ``infos["action_mask"]``
    (``(num_envs, n_actions)`` int8). Time limit 200, the registration's."""

    _single = TaxiEnv
    _masks: Optional[np.ndarray] = None

    def _extra(self, obs: np.ndarray) -> dict:
        if TaxiVectorEnv._masks is None:
            TaxiVectorEnv._masks = np.array([_core.taxi_action_mask(s)
                                             for s in range(self.single_observation_space.n)], dtype=np.int8)
        return {"action_mask": TaxiVectorEnv._masks[np.asarray(obs, dtype=np.int64)]}
