"""The toy-text tasks: FrozenLake-v1, FrozenLake8x8-v1, CliffWalking-v1 (and its slippery
variant) and Taxi-v4, bit for bit Gymnasium's (``gymnasium.envs.toy_text``; docs#toy-text).

Each step is the library's model (``ftql._core.ToyCore``, the same ``env.P`` the learners and
``ftql solve`` read); the draws are Gymnasium's own: one ``self.np_random.random()`` per reset and
per step, compared with the running sum of the outcome probabilities as ``categorical_sample``
compares them. ``env.unwrapped.P`` is the library's model in Gymnasium's layout.
"""

from __future__ import annotations

from typing import Optional

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _core
from .envs import _check_render_mode, _check_seed


class _ToyText(gym.Env):
    """What the three share: the core, the spaces, reset and step."""

    metadata = {"render_modes": [], "render_fps": 4}

    def __init__(self, name: str, core: str, params: dict, render_mode: Optional[str]):
        _check_render_mode(name, render_mode)
        self.render_mode = None
        self._core_name, self._params = core, {k: float(v) for k, v in params.items()}
        self._core = _core.ToyCore(core, self._params)
        self.observation_space = spaces.Discrete(self._core.n_states)
        self.action_space = spaces.Discrete(self._core.n_actions)
        self.s: Optional[int] = None
        self.lastaction: Optional[int] = None
        self._P = None

    @property
    def P(self) -> dict:
        """Gymnasium's ``env.P``: ``P[s][a]`` the list of ``(prob, next, reward, terminated)``."""
        if self._P is None:
            self._P = {s: {a: [self._outcome(o) for o in self._core.outcomes(s, a)]
                           for a in range(self.action_space.n)}
                       for s in range(self.observation_space.n)}
        return self._P

    def _outcome(self, o):
        p, s, r, t = o
        return (p, s, self._reward(r), bool(t))

    def _reward(self, r: float):
        return int(r)

    def _info(self, prob) -> dict:
        return {"prob": prob}

    def step(self, action: int):
        if not self.action_space.contains(action):
            raise ValueError(f"{action!r} ({type(action)}) is not a valid action: allowed are "
                             f"0..{self.action_space.n - 1}")
        if self.s is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        s, r, terminated, p = self._core.step(self.s, int(action), float(self.np_random.random()))
        self.s, self.lastaction = int(s), int(action)
        return self.s, self._reward(r), bool(terminated), False, self._info(p)

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        _check_seed(seed)
        super().reset(seed=seed)
        self.s = int(self._core.start(float(self.np_random.random())))
        self.lastaction = None
        return self.s, self._info(self._reset_prob)

    _reset_prob = 1

    def render(self):
        return None


class FrozenLakeEnv(_ToyText):
    """FrozenLake-v1 (``map_name="4x4"``) and FrozenLake8x8-v1 (``"8x8"``), bit for bit
    ``gymnasium.envs.toy_text.FrozenLakeEnv`` with the same keyword arguments. Custom ``desc``
    maps and random maps are not taken (ValueError)."""

    def __init__(self, render_mode: Optional[str] = None, desc=None, map_name: str = "4x4",
                 is_slippery: bool = True, success_rate: float = 1.0 / 3.0,
                 reward_schedule: tuple = (1, 0, 0)):
        if desc is not None:
            raise ValueError("desc: ftql's FrozenLake takes Gymnasium's maps only (map_name='4x4' or '8x8')")
        if map_name not in ("4x4", "8x8"):
            raise ValueError(f"map_name={map_name!r}: allowed are '4x4' and '8x8'")
        if len(reward_schedule) != 3:
            raise ValueError(f"reward_schedule={reward_schedule!r}: three rewards (goal, hole, frozen)")
        self.reward_schedule = tuple(reward_schedule)
        self.map_name = map_name
        super().__init__("FrozenLakeEnv", "frozenlake" if map_name == "4x4" else "frozenlake8x8",
                         {"is_slippery": bool(is_slippery), "success_rate": success_rate,
                          "reward_goal": reward_schedule[0], "reward_hole": reward_schedule[1],
                          "reward_frozen": reward_schedule[2]}, render_mode)
        n = int(round(self.observation_space.n ** 0.5))
        self.nrow = self.ncol = n
        self.reward_range = (min(reward_schedule), max(reward_schedule))

    def _reward(self, r: float):
        # The schedule's own value (an int for Gymnasium's default).
        return next((x for x in self.reward_schedule if x == r), int(r))


class CliffWalkingEnv(_ToyText):
    """CliffWalking-v1 (and ``is_slippery=True``, CliffWalkingSlippery-v1), bit for bit
    ``gymnasium.envs.toy_text.CliffWalkingEnv``."""

    def __init__(self, render_mode: Optional[str] = None, is_slippery: bool = False):
        self.is_slippery = bool(is_slippery)
        super().__init__("CliffWalkingEnv", "cliffwalking", {"is_slippery": self.is_slippery}, render_mode)
        self.shape = (4, 12)
        self.start_state_index = 36


class TaxiEnv(_ToyText):
    """Taxi-v4, bit for bit ``gymnasium.envs.toy_text.TaxiEnv``, ``info["action_mask"]`` and
    ``fickle_passenger`` included: the fickleness drawn at the reset and the new destination at the
    change with Gymnasium's own ``np_random`` calls (docs#toy-text)."""

    _reset_prob = 1.0

    def __init__(self, render_mode: Optional[str] = None, is_rainy: bool = False,
                 fickle_passenger: bool = False, rainy_probability: float = 0.8,
                 fickle_probability: float = 0.3):
        self.is_rainy, self.fickle_passenger = bool(is_rainy), bool(fickle_passenger)
        self.rainy_probability, self.fickle_probability = rainy_probability, fickle_probability
        self.fickle_step = False
        # The model without the fickleness (Gymnasium's env.P); the change is made here, with
        # Gymnasium's draws, as its TaxiEnv.step makes it.
        super().__init__("TaxiEnv", "taxi", {"is_rainy": self.is_rainy,
                                             "rainy_probability": rainy_probability,
                                             "fickle_probability": fickle_probability}, render_mode)
        self.locs = [(0, 0), (0, 4), (4, 0), (4, 3)]

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        s, info = super().reset(seed=seed, options=options)
        self.fickle_step = self.fickle_passenger and self.np_random.random() < self.fickle_probability
        return s, info

    def step(self, action: int):
        shadow = self.s
        out = super().step(action)
        if self.fickle_step and shadow is not None:
            row, col, pass_loc, dest = self.decode(shadow)
            r, c, p, _ = self.decode(self.s)
            if pass_loc == 4 and (r, c) != (row, col):
                self.fickle_step = False
                possible = [i for i in range(len(self.locs)) if i != dest]
                self.s = self.encode(r, c, p, int(self.np_random.choice(possible)))
                return (self.s, out[1], out[2], out[3], self._info(out[4]["prob"]))
        return out

    def action_mask(self, state: int) -> np.ndarray:
        return np.array(_core.taxi_action_mask(int(state)), dtype=np.int8)

    def _info(self, prob) -> dict:
        return {"prob": prob, "action_mask": self.action_mask(self.s)}

    @staticmethod
    def encode(taxi_row: int, taxi_col: int, pass_loc: int, dest_idx: int) -> int:
        return ((taxi_row * 5 + taxi_col) * 5 + pass_loc) * 4 + dest_idx

    @staticmethod
    def decode(i: int) -> tuple[int, int, int, int]:
        return i // 100, (i // 20) % 5, (i // 4) % 5, i % 4
