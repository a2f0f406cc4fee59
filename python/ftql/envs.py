"""The single environments of the continuous-state tasks: MountainCar-v0, CartPole-v1 and
Acrobot-v1, bit for bit Gymnasium's (``gymnasium.envs.classic_control``), and the generic class
any such task of the registry gets.

Each step is the library's scalar reference with the C library's trigonometry
(``ftql._core.EnvCore``: the state, termination, reward and observation are the library's);
the reset is the library's too, fed by Gymnasium's own ``self.np_random``. Spaces and parameters
are the library's (``src/env/<name>/``), not restated here.
"""

from __future__ import annotations

import math
from typing import Any, Optional

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.envs.classic_control import utils as classic_control_utils

from . import _core, _registry, render


def _space(d: dict) -> spaces.Space:
    """A space as ``env_info`` and ``EnvCore.observation_space`` give it: Gymnasium's float32 box,
    or ``Discrete``."""
    if d["observation_kind"] == "discrete":
        return spaces.Discrete(d["observation_n"])
    return spaces.Box(np.array(d["observation_low"], dtype=np.float32),
                      np.array(d["observation_high"], dtype=np.float32), dtype=np.float32)


def _check_seed(seed) -> None:
    if seed is not None and (not isinstance(seed, (int, np.integer)) or seed < 0):
        raise ValueError(f"seed must be a non-negative int, got {seed!r}")


class _RegistryEnv(gym.Env):
    """What every single env shares: its task of the registry (``_task``, set by
    ``@_registry.named`` or on a generic class), its parameters and core, and its spaces."""

    metadata: dict[str, Any] = {"render_modes": [], "render_fps": 30}
    _task = ""

    def _init(self, task: str, params: dict, render_mode: Optional[str]) -> None:
        render.check_mode(self, render_mode)
        self.render_mode = render_mode
        self._view = None if render_mode is None else render.View(task, render_mode, self._sync_view)
        # The task and its parameters by the library's names: what the vector env builds on.
        self._task, self._params = task, dict(params)
        self._core = _core.EnvCore(task, self._params)
        self.observation_space = _space(self._core.observation_space)
        self.action_space = spaces.Discrete(self._core.n_actions)

    def _check_step(self, action) -> None:
        if not self.action_space.contains(action):
            raise ValueError(f"{action!r} ({type(action)}) is not a valid action: allowed are "
                             f"0..{self.action_space.n - 1}")

    @classmethod
    def _registration_kwargs(cls, task: str) -> dict:
        """The keyword arguments that make family member ``task`` of ``cls._task``: the parameters
        whose defaults differ (CliffWalkingSlippery-v1: ``is_slippery=True``)."""
        base = _registry.INFO[cls._task]["params"]
        return {k: v for k, v in _registry.INFO[task]["params"].items() if v != base[k]}

    def _sync_view(self, view: gym.Env) -> None:
        """Copy the state onto Gymnasium's env ``view``: what its ``render`` reads."""
        view.state = self.state

    def render(self):
        """Gymnasium's frame of the current state (``ftql.render``): an RGB array, an ANSI string,
        or ``None`` (``"human"``, which draws in a window)."""
        if self._view is None:
            gym.logger.warn("You are calling render method without specifying any render mode. "
                            f'You can specify the render_mode at initialization, e.g. '
                            f'gym.make("ftql/{_registry.INFO[self._task]["gym_id"]}", render_mode="rgb_array")')
            return None
        return self._view.frame()

    def _shown(self, out):
        """``out``, after the frame that ``"human"`` draws at each reset and step, as Gymnasium's do."""
        if self.render_mode == "human":
            self.render()
        return out

    def close(self):
        if self._view is not None:
            self._view.close()
        super().close()


class _ClassicEnv(_RegistryEnv):
    """A continuous-state task of the registry (a ``Box`` observation): the library's reset and
    step, Gymnasium's draws. Keyword arguments are the task's parameters."""

    metadata: dict[str, Any] = {"render_modes": render.CLASSIC_MODES, "render_fps": 30}

    def __init__(self, render_mode: Optional[str] = None, **params):
        self._init(self._task, params, render_mode)
        self.state: Optional[np.ndarray] = None

    def step(self, action: int):
        self._check_step(action)
        if self.state is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        state, terminated, reward, obs = self._core.step(self.state.tolist(), int(action), self.np_random.random)
        self.state = np.array(state, dtype=np.float64)
        return self._shown((np.array(obs, dtype=np.float32), reward, terminated, False, {}))

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        _check_seed(seed)
        super().reset(seed=seed)
        low = high = None
        if options is not None:
            box_low, box_high = self._core.start_box
            low, high = classic_control_utils.maybe_parse_reset_bounds(options, box_low[0], box_high[0])
        state, obs = self._core.reset(self.np_random.random, low, high)
        self.state = np.array(state, dtype=np.float64)
        return self._shown((self._reset_obs(obs), {}))

    def _reset_obs(self, obs: list) -> np.ndarray:
        """The reset's observation: the library's, cast to float32."""
        return np.array(obs, dtype=np.float32)


@_registry.named
class MountainCarEnv(_ClassicEnv):
    """MountainCar-v0, bit for bit ``gymnasium.envs.classic_control.MountainCarEnv``: each step
    is the library's scalar reference with the C library's cos, the reset draws from
    Gymnasium's own ``self.np_random``. Register name: ``gymnasium.make("ftql/MountainCar-v0")``,
    which adds the 200-step ``TimeLimit`` as ``gymnasium.make("MountainCar-v0")`` does.
    """

    def __init__(self, render_mode: Optional[str] = None, goal_velocity: float = 0):
        if not isinstance(goal_velocity, (int, float)) or not math.isfinite(goal_velocity):
            raise ValueError(f"goal_velocity must be a finite number, got {goal_velocity!r}")
        super().__init__(render_mode, goal_velocity=float(goal_velocity))
        f = self._core.fields
        self.min_position, self.max_position = f["min_position"], f["max_position"]
        self.max_speed, self.goal_position = f["max_speed"], f["goal_position"]
        self.goal_velocity = goal_velocity
        self.force, self.gravity = f["force"], f["gravity"]
        self.low, self.high = self.observation_space.low, self.observation_space.high


@_registry.named
class CartPoleEnv(_ClassicEnv):
    """CartPole-v1, bit for bit ``gymnasium.envs.classic_control.CartPoleEnv``: each step is the
    library's scalar reference with the C library's sin and cos, its reward the library's (1 per
    step, the terminating one included); the reset draws ``uniform(-0.05, 0.05, size=4)`` from
    Gymnasium's own ``self.np_random``. Register name: ``gymnasium.make("ftql/CartPole-v1")``, with
    the 500-step ``TimeLimit``. As Gymnasium's, a step after termination returns reward 0.
    """

    metadata = {"render_modes": render.CLASSIC_MODES, "render_fps": 50}

    def __init__(self, render_mode: Optional[str] = None):
        super().__init__(render_mode)
        f = self._core.fields
        self.x_threshold, self.theta_threshold_radians = f["x_threshold"], f["theta_threshold_radians"]
        self.steps_beyond_terminated: Optional[int] = None

    def step(self, action: int):
        obs, reward, terminated, truncated, info = super().step(action)
        # Gymnasium's CartPoleEnv, not the task: a step taken after the terminating one (which it
        # warns of) pays 0.
        if terminated:
            if self.steps_beyond_terminated is None:
                self.steps_beyond_terminated = 0
            else:
                self.steps_beyond_terminated += 1
                reward = 0.0
        return obs, reward, terminated, truncated, info

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        out = super().reset(seed=seed, options=options)
        self.steps_beyond_terminated = None
        return out


@_registry.named
class AcrobotEnv(_ClassicEnv):
    """Acrobot-v1, bit for bit ``gymnasium.envs.classic_control.AcrobotEnv`` (book dynamics, RK4,
    no torque noise): each step is the library's scalar reference with the C library's sin, cos and
    pow; the reset draws ``uniform(-0.1, 0.1, size=4)`` from Gymnasium's own ``self.np_random`` and
    casts it to float32, and the reset observation is numpy's float32 cos and sin of those angles,
    as Gymnasium computes it. Register name: ``gymnasium.make("ftql/Acrobot-v1")``, with the
    500-step ``TimeLimit``.
    """

    metadata = {"render_modes": render.CLASSIC_MODES, "render_fps": 15}

    def _reset_obs(self, obs: list) -> np.ndarray:
        # Gymnasium's _get_ob: numpy's float32 cos and sin, which differ from the correctly rounded
        # ones the library gives for about 1 angle in 10^3.
        s = self.state.astype(np.float32)
        return np.array([np.cos(s[0]), np.sin(s[0]), np.cos(s[1]), np.sin(s[1]), s[2], s[3]],
                        dtype=np.float32)

    def _sync_view(self, view: gym.Env) -> None:
        # Gymnasium keeps the reset's state as float32 (its cos and sin in the frame are float32
        # ones), a step's as float64.
        view.state = self.state.astype(np.float32) if self._fresh else self.state

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        self._fresh = True
        return super().reset(seed=seed, options=options)

    def step(self, action: int):
        self._fresh = False
        return super().step(action)
