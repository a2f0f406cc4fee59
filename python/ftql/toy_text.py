"""The toy-text tasks: FrozenLake-v1, FrozenLake8x8-v1, CliffWalking-v1 (and its slippery
variant) and Taxi-v4, bit for bit Gymnasium's (``gymnasium.envs.toy_text``; docs#toy-text), and
the generic class any toy-text task of the registry gets.

Each step is the library's model (``ftql._core.EnvCore``, the same ``env.P`` the learners and
``ftql solve`` read); the draws are Gymnasium's own: one ``self.np_random.random()`` per reset and
per step, compared with the running sum of the outcome probabilities as ``categorical_sample``
compares them. ``env.unwrapped.P`` is the library's model in Gymnasium's layout.
"""

from __future__ import annotations

import math
from typing import Any, Optional

import gymnasium as gym
import numpy as np

from . import _core, _registry, render
from .envs import _check_seed, _RegistryEnv


class _ToyText(_RegistryEnv):
    """A toy-text task of the registry: the model, the spaces, reset and step. Keyword arguments
    are the task's parameters."""

    metadata = {"render_modes": render.TOY_TEXT_MODES, "render_fps": 4}
    # Gymnasium's reset info["prob"]: the int 1 (Taxi's is 1.0).
    _reset_prob: Any = 1

    def __init__(self, render_mode: Optional[str] = None, **params):
        self._init(self._task, params, render_mode)

    def _init(self, task: str, params: dict, render_mode: Optional[str]) -> None:
        super()._init(task, params, render_mode)
        self.s: Optional[int] = None
        self.lastaction: Optional[int] = None
        self._P = None

    @property
    def P(self) -> dict:
        """Gymnasium's ``env.P``: ``P[s][a]`` the list of ``(prob, next, reward, terminated)``."""
        if self._P is None:
            self._P = {s: {a: [(p, n, self._reward(r), t) for p, n, r, t in self._core.outcomes(s, a)]
                           for a in range(self.action_space.n)}
                       for s in range(self.observation_space.n)}
        return self._P

    def _reward(self, r: float):
        """The reward as Gymnasium's toy-text tasks pay it: a Python int where it is whole."""
        return int(r) if r.is_integer() else r

    def _info(self, prob) -> dict:
        return {"prob": prob}

    def _sample(self, action: int, u: float) -> tuple[int, float, bool, float]:
        """The model's outcome of ``action`` from ``self.s`` for the draw ``u``."""
        return self._core.sample(self.s, action, u)

    def step(self, action: int):
        self._check_step(action)
        if self.s is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        s, r, terminated, p = self._sample(int(action), float(self.np_random.random()))
        self.s, self.lastaction = int(s), int(action)
        return self._shown((self.s, self._reward(r), bool(terminated), False, self._info(p)))

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        _check_seed(seed)
        super().reset(seed=seed)
        self.s = int(self._core.start(float(self.np_random.random())))
        self.lastaction = None
        return self._shown((self.s, self._info(self._reset_prob)))

    def _sync_view(self, view: gym.Env) -> None:
        view.s, view.lastaction = self.s, self.lastaction


@_registry.named
class FrozenLakeEnv(_ToyText):
    """FrozenLake-v1 (``map_name="4x4"``) and FrozenLake8x8-v1 (``"8x8"``), bit for bit
    ``gymnasium.envs.toy_text.FrozenLakeEnv`` with the same keyword arguments. Custom ``desc``
    maps and random maps are not taken (ValueError)."""

    def __init__(self, render_mode: Optional[str] = None, desc=None, map_name: str = "4x4",
                 is_slippery: bool = True, success_rate: float = 1.0 / 3.0,
                 reward_schedule: tuple = (1, 0, 0)):
        if desc is not None:
            raise ValueError(f"desc: ftql.{type(self).__name__} takes Gymnasium's maps only (map_name=...)")
        maps = {self._map_name(t): t for t in _registry.members(FrozenLakeEnv)}
        if map_name not in maps:
            raise ValueError(f"map_name={map_name!r}: allowed are {', '.join(map(repr, maps))}")
        if len(reward_schedule) != 3:
            raise ValueError(f"reward_schedule={reward_schedule!r}: three rewards (goal, hole, frozen)")
        self.reward_schedule = tuple(reward_schedule)
        self.map_name = map_name
        self._init(maps[map_name], {"is_slippery": bool(is_slippery), "success_rate": success_rate,
                                    "reward_goal": reward_schedule[0], "reward_hole": reward_schedule[1],
                                    "reward_frozen": reward_schedule[2]}, render_mode)
        self.nrow = self.ncol = math.isqrt(self.observation_space.n)
        self.reward_range = (min(reward_schedule), max(reward_schedule))

    @staticmethod
    def _map_name(task: str) -> str:
        """Gymnasium's ``map_name`` of a lake task: its square's side, from its states."""
        n = math.isqrt(_registry.INFO[task]["observation_n"])
        return f"{n}x{n}"

    @classmethod
    def _registration_kwargs(cls, task: str) -> dict:
        # Gymnasium names the map of every FrozenLake registration.
        return {"map_name": cls._map_name(task), **super()._registration_kwargs(task)}

    def _reward(self, r: float):
        # The schedule's own value (an int for Gymnasium's default).
        return next((x for x in self.reward_schedule if x == r), int(r))


@_registry.named
class CliffWalkingEnv(_ToyText):
    """CliffWalking-v1 (and ``is_slippery=True``, CliffWalkingSlippery-v1), bit for bit
    ``gymnasium.envs.toy_text.CliffWalkingEnv``."""

    def __init__(self, render_mode: Optional[str] = None, is_slippery: bool = False):
        self.is_slippery = bool(is_slippery)
        self._init(self._task, {"is_slippery": self.is_slippery}, render_mode)
        # Gymnasium's attributes; the grid's shape is not in the library's public model.
        self.shape = (4, 12)
        self.start_state_index = self._core.start(0.0)


@_registry.named
class TaxiEnv(_ToyText):
    """Taxi-v4, bit for bit ``gymnasium.envs.toy_text.TaxiEnv``, ``info["action_mask"]`` and
    ``fickle_passenger`` included: the fickleness drawn at the reset and the new destination at the
    change with Gymnasium's own ``np_random`` calls, the change itself the library's model
    (docs#toy-text)."""

    _reset_prob = 1.0

    def __init__(self, render_mode: Optional[str] = None, is_rainy: bool = False,
                 fickle_passenger: bool = False, rainy_probability: float = 0.8,
                 fickle_probability: float = 0.3):
        self.is_rainy, self.fickle_passenger = bool(is_rainy), bool(fickle_passenger)
        self.rainy_probability, self.fickle_probability = rainy_probability, fickle_probability
        self.fickle_step, self._heading = False, 0
        params = {"is_rainy": self.is_rainy, "rainy_probability": rainy_probability,
                  "fickle_probability": fickle_probability}
        # Gymnasium's env.P and start: the model without the fickleness.
        self._init(self._task, params, render_mode)
        # The model with it (the vector env's task), whose fickle passenger is a hidden block of
        # the state: s + n * (1 + j), fickle to the j-th other stand. A step out of the blocks is
        # the change of destination.
        self._params = dict(params, fickle_passenger=self.fickle_passenger)
        self._fickle = _core.EnvCore(self._task, self._params) if self.fickle_passenger else None
        self.locs = _core.taxi_locs()

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        s, info = super().reset(seed=seed, options=options)
        # Gymnasium's draw after the start's: is the passenger fickle this episode?
        self.fickle_step = self.fickle_passenger and self.np_random.random() < self.fickle_probability
        return s, info

    def _sample(self, action: int, u: float) -> tuple[int, float, bool, float]:
        if not self.fickle_step:
            return super()._sample(action, u)
        n = self.observation_space.n
        s, r, terminated, p = self._fickle.sample(self.s + n, action, u)
        if s >= n:
            return s % n, r, terminated, p
        # The passenger changed their mind: Gymnasium draws the new stand now, np_random.choice
        # of the others (one draw of choice(k), k = the fickle blocks).
        self.fickle_step = False
        j = int(self.np_random.choice(self._fickle.n_states // n - 1))
        return self._fickle.sample(self.s + n * (1 + j), action, u)[0], r, terminated, p

    def _sync_view(self, view: gym.Env) -> None:
        super()._sync_view(view)
        # Gymnasium's taxi faces south after a reset and turns, in each frame drawn, to the last
        # move (not to a pickup or drop-off). Kept here, not on Gymnasium's env, so that a copy
        # of this env draws as the original.
        if self.lastaction is None or self.lastaction < 4:
            self._heading = self.lastaction or 0
        view.taxi_orientation = self._heading

    def action_mask(self, state: int) -> np.ndarray:
        return np.array(_core.taxi_action_mask(int(state)), dtype=np.int8)

    def _info(self, prob) -> dict:
        return {"prob": prob, "action_mask": self.action_mask(self.s)}

    @staticmethod
    def encode(taxi_row: int, taxi_col: int, pass_loc: int, dest_idx: int) -> int:
        return _core.taxi_encode(int(taxi_row), int(taxi_col), int(pass_loc), int(dest_idx))

    @staticmethod
    def decode(i: int) -> tuple[int, int, int, int]:
        return _core.taxi_decode(int(i))
