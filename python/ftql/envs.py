"""The single environments: MountainCar-v0, CartPole-v1 and Acrobot-v1, bit for bit Gymnasium's
(``gymnasium.envs.classic_control``), each step ftql's scalar reference."""

from __future__ import annotations

import math
from typing import Optional

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.envs.classic_control import utils as classic_control_utils

from . import _core

_MIN_POSITION, _MAX_POSITION, _MAX_SPEED = -1.2, 0.6, 0.07
_GOAL_POSITION = 0.5
# Spaces and parameters as the library declares them (``src/env/<name>/``), not a second time here.
_INFO = {name: _core.env_info(name) for name in ("mountaincar", "cartpole", "acrobot")}
_FORCE, _GRAVITY = _INFO["mountaincar"]["params"]["force"], _INFO["mountaincar"]["params"]["gravity"]


def _observation_space(name: str) -> spaces.Box:
    """The library's observation space of ``name``: Gymnasium's float32 box."""
    info = _INFO[name]
    return spaces.Box(np.array(info["observation_low"], dtype=np.float32),
                      np.array(info["observation_high"], dtype=np.float32), dtype=np.float32)


def _reset_bounds(options: Optional[dict]) -> tuple[float, float]:
    """Gymnasium's ``utils.maybe_parse_reset_bounds(options, -0.6, -0.4)``."""
    return classic_control_utils.maybe_parse_reset_bounds(options, -0.6, -0.4)


class MountainCarEnv(gym.Env):
    """MountainCar-v0, bit for bit: each step is the library's scalar reference with the C
    library's cos (``ftql._core.step_car``); reset draws from Gymnasium's own ``self.np_random``. Register name:
    ``gymnasium.make("ftql/MountainCar-v0")``, which adds the 200-step ``TimeLimit`` as
    ``gymnasium.make("MountainCar-v0")`` does.
    """

    metadata = {"render_modes": [], "render_fps": 30}

    def __init__(self, render_mode: Optional[str] = None, goal_velocity: float = 0):
        if render_mode is not None:
            raise ValueError(
                f"render_mode={render_mode!r} is not supported: ftql.MountainCarEnv renders nothing (use None)"
            )
        if not isinstance(goal_velocity, (int, float)) or not math.isfinite(goal_velocity):
            raise ValueError(f"goal_velocity must be a finite number, got {goal_velocity!r}")
        self.render_mode = None
        self.min_position, self.max_position = _MIN_POSITION, _MAX_POSITION
        self.max_speed, self.goal_position = _MAX_SPEED, _GOAL_POSITION
        self.goal_velocity = goal_velocity
        self.force, self.gravity = _FORCE, _GRAVITY
        self.observation_space = _observation_space("mountaincar")
        self.low, self.high = self.observation_space.low, self.observation_space.high
        self.action_space = spaces.Discrete(_INFO["mountaincar"]["n_actions"])
        self.state: Optional[np.ndarray] = None

    def step(self, action: int):
        if not self.action_space.contains(action):
            raise ValueError(f"{action!r} ({type(action)}) is not a valid action: allowed are 0, 1, 2")
        if self.state is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        # The library's scalar reference (docs#mountain-car with the C library's cos), as Gymnasium computes it.
        position, velocity = _core.step_car(float(self.state[0]), float(self.state[1]), int(action))
        terminated = bool(position >= self.goal_position and velocity >= self.goal_velocity)
        self.state = np.array([position, velocity])
        return np.array(self.state, dtype=np.float32), -1.0, terminated, False, {}

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        if seed is not None and (not isinstance(seed, (int, np.integer)) or seed < 0):
            raise ValueError(f"seed must be a non-negative int, got {seed!r}")
        super().reset(seed=seed)
        low, high = _reset_bounds(options)
        self.state = np.array([self.np_random.uniform(low=low, high=high), 0])
        return np.array(self.state, dtype=np.float32), {}

    def render(self):
        return None


def _check_render_mode(name: str, render_mode: Optional[str]) -> None:
    if render_mode is not None:
        raise ValueError(f"render_mode={render_mode!r} is not supported: ftql.{name} renders nothing (use None)")


def _check_seed(seed) -> None:
    if seed is not None and (not isinstance(seed, (int, np.integer)) or seed < 0):
        raise ValueError(f"seed must be a non-negative int, got {seed!r}")


class CartPoleEnv(gym.Env):
    """CartPole-v1, bit for bit ``gymnasium.envs.classic_control.CartPoleEnv``: each step is the
    library's scalar reference with the C library's sin and cos (``ftql._core.step_classic``); reset
    draws ``uniform(-0.05, 0.05, size=4)`` from Gymnasium's own ``self.np_random``. Register name:
    ``gymnasium.make("ftql/CartPole-v1")``, with the 500-step ``TimeLimit``. As Gymnasium's, a step
    after termination returns reward 0.
    """

    metadata = {"render_modes": [], "render_fps": 50}
    _RESET_BOUND = 0.05  # uniform(-0.05, 0.05): the reset box vector envs share

    def __init__(self, render_mode: Optional[str] = None):
        _check_render_mode("CartPoleEnv", render_mode)
        self.render_mode = None
        params = _INFO["cartpole"]["params"]
        self.x_threshold = params["x_threshold"]
        self.theta_threshold_radians = params["theta_threshold_radians"]
        self.action_space = spaces.Discrete(_INFO["cartpole"]["n_actions"])
        self.observation_space = _observation_space("cartpole")
        self.state: Optional[np.ndarray] = None
        self.steps_beyond_terminated: Optional[int] = None

    def step(self, action: int):
        if not self.action_space.contains(action):
            raise ValueError(f"{action!r} ({type(action)}) is not a valid action: allowed are 0, 1")
        if self.state is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        state, terminated, _ = _core.step_classic("cartpole", [float(x) for x in self.state], int(action))
        self.state = np.array(state, dtype=np.float64)
        if not terminated:
            reward = 1.0
        elif self.steps_beyond_terminated is None:
            self.steps_beyond_terminated = 0
            reward = 1.0
        else:
            self.steps_beyond_terminated += 1
            reward = 0.0
        return np.array(self.state, dtype=np.float32), reward, terminated, False, {}

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        _check_seed(seed)
        super().reset(seed=seed)
        low, high = classic_control_utils.maybe_parse_reset_bounds(options, -0.05, 0.05)
        self.state = self.np_random.uniform(low=low, high=high, size=(4,))
        self.steps_beyond_terminated = None
        return np.array(self.state, dtype=np.float32), {}

    def render(self):
        return None


class AcrobotEnv(gym.Env):
    """Acrobot-v1, bit for bit ``gymnasium.envs.classic_control.AcrobotEnv`` (book dynamics, RK4,
    no torque noise): each step is the library's scalar reference with the C library's sin, cos and
    pow (``ftql._core.step_classic``); reset draws ``uniform(-0.1, 0.1, size=4)`` from Gymnasium's own
    ``self.np_random`` and casts it to float32, and the reset observation is numpy's float32 cos and
    sin of those angles, as Gymnasium computes it. Register name: ``gymnasium.make("ftql/Acrobot-v1")``,
    with the 500-step ``TimeLimit``.
    """

    metadata = {"render_modes": [], "render_fps": 15}
    _RESET_BOUND = 0.1

    def __init__(self, render_mode: Optional[str] = None):
        _check_render_mode("AcrobotEnv", render_mode)
        self.render_mode = None
        self.observation_space = _observation_space("acrobot")
        self.action_space = spaces.Discrete(_INFO["acrobot"]["n_actions"])
        self.state: Optional[np.ndarray] = None

    def _get_ob(self):
        s = self.state
        return np.array([np.cos(s[0]), np.sin(s[0]), np.cos(s[1]), np.sin(s[1]), s[2], s[3]],
                        dtype=np.float32)

    def step(self, action: int):
        if not self.action_space.contains(action):
            raise ValueError(f"{action!r} ({type(action)}) is not a valid action: allowed are 0, 1, 2")
        if self.state is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        state, terminated, obs = _core.step_classic("acrobot", [float(x) for x in self.state], int(action))
        self.state = np.array(state, dtype=np.float64)
        reward = -1.0 if not terminated else 0.0
        return np.array(obs, dtype=np.float32), reward, terminated, False, {}

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        _check_seed(seed)
        super().reset(seed=seed)
        low, high = classic_control_utils.maybe_parse_reset_bounds(options, -0.1, 0.1)
        self.state = self.np_random.uniform(low=low, high=high, size=(4,)).astype(np.float32)
        return self._get_ob(), {}

    def render(self):
        return None
