"""ftql from Python: Gymnasium-exact MountainCar-v0, CartPole-v1 and Acrobot-v1, vector envs at
SIMD speed, every learner, and trained models you can keep.

>>> import gymnasium as gym, ftql
>>> env = gym.make("ftql/CartPole-v1")              # bit for bit gymnasium.make("CartPole-v1")
>>> obs, info = env.reset(seed=0)
>>> venv = ftql.AcrobotVectorEnv(1024, mode="fast")
>>> obs, info = venv.reset(seed=0)
>>> rows = ftql.train(algo="ql", seeds=range(8), episodes=500)
>>> out = ftql.train("dqn", [0], env="cartpole", total_steps=2000, net=[16])
>>> actions, _ = out["models"][0].predict(env.reset(seed=1)[0])  # greedy, as SB3's predict

The single env follows ``gymnasium.envs.classic_control.MountainCarEnv`` (C library cos, Gymnasium's
own seeding through ``self.np_random``); the vector env runs on ftql's batch engine with numpy's
PCG64 reproduced in Rust, so ``reset(seed=s)`` seeds sub-env ``i`` with ``s + i`` exactly as
``gymnasium.vector.SyncVectorEnv`` does.
"""

from __future__ import annotations


def _check_cpu() -> None:
    """ImportError, not SIGILL, when this build of ftql uses CPU features this CPU lacks.

    A wheel built with ``-C target-cpu=native`` on an AVX-512 machine would crash an older CPU at
    its first AVX-512 instruction. The check is baseline C inside the extension (ftql's
    ``src/cpu.c``): ``ctypes`` loads the extension's file and calls it before Python runs any of
    the extension's vectorised code, so it runs on any x86-64 CPU.
    """
    import ctypes
    import importlib.machinery
    import os
    import platform

    if platform.machine().lower() not in ("x86_64", "amd64"):
        return
    here = os.path.dirname(os.path.abspath(__file__))
    paths = [os.path.join(here, "_core" + s) for s in importlib.machinery.EXTENSION_SUFFIXES]
    path = next((p for p in paths if os.path.exists(p)), None)
    if path is None:
        return  # the import below names what is missing
    lib = ctypes.CDLL(path)
    lib.ftql_py_cpu_missing.argtypes = [ctypes.c_char_p, ctypes.c_size_t]
    lib.ftql_py_cpu_missing.restype = ctypes.c_size_t
    lib.ftql_py_cpu_advice.restype = ctypes.c_char_p
    names = ctypes.create_string_buffer(512)
    if lib.ftql_py_cpu_missing(names, len(names)):
        raise ImportError(f"ftql: this CPU lacks {names.value.decode()}"
                          f"{lib.ftql_py_cpu_advice().decode()}")


_check_cpu()

import math
from typing import Any, Iterable, Optional

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.envs.classic_control import utils as classic_control_utils
from gymnasium.vector import VectorEnv
from gymnasium.vector.utils import batch_space

from . import _core

__all__ = ["MountainCarEnv", "MountainCarVectorEnv", "CartPoleEnv", "AcrobotEnv", "CartPoleVectorEnv",
           "AcrobotVectorEnv", "Model", "train", "load",
           "study", "__version__"]
__version__ = _core.__version__

_MIN_POSITION, _MAX_POSITION, _MAX_SPEED = -1.2, 0.6, 0.07
_GOAL_POSITION, _FORCE, _GRAVITY = 0.5, 0.001, 0.0025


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
        self.low = np.array([self.min_position, -self.max_speed], dtype=np.float32)
        self.high = np.array([self.max_position, self.max_speed], dtype=np.float32)
        self.action_space = spaces.Discrete(3)
        self.observation_space = spaces.Box(self.low, self.high, dtype=np.float32)
        self.state: Optional[np.ndarray] = None

    def step(self, action: int):
        if not self.action_space.contains(action):
            raise ValueError(f"{action!r} ({type(action)}) is not a valid action: allowed are 0, 1, 2")
        if self.state is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        # The library's scalar reference (SPEC §1 with the C library's cos), as Gymnasium computes it.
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
        self.x_threshold = 2.4
        self.theta_threshold_radians = 12 * 2 * math.pi / 360
        high = np.array([self.x_threshold * 2, np.inf, self.theta_threshold_radians * 2, np.inf],
                        dtype=np.float32)
        self.action_space = spaces.Discrete(2)
        self.observation_space = spaces.Box(-high, high, dtype=np.float32)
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
        high = np.array([1.0, 1.0, 1.0, 1.0, 4 * math.pi, 9 * math.pi], dtype=np.float32)
        self.observation_space = spaces.Box(low=-high, high=high, dtype=np.float32)
        self.action_space = spaces.Discrete(3)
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
        low = np.array([_MIN_POSITION, -_MAX_SPEED], dtype=np.float32)
        high = np.array([_MAX_POSITION, _MAX_SPEED], dtype=np.float32)
        self.single_observation_space = spaces.Box(low, high, dtype=np.float32)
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
        a = np.asarray(actions)
        if a.shape != (self.num_envs,):
            raise ValueError(f"actions must have shape ({self.num_envs},), got {a.shape}")
        if a.dtype != np.int64:
            if not np.issubdtype(a.dtype, np.integer):
                raise ValueError(f"actions must be integers 0, 1, 2, got dtype {a.dtype}")
            a = a.astype(np.int64)
        obs, rewards, terminated, truncated, final_obs, ended = self._core.step(np.ascontiguousarray(a), self.copy)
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
        a = np.asarray(actions)
        if a.shape != (self.num_envs,):
            raise ValueError(f"actions must have shape ({self.num_envs},), got {a.shape}")
        if a.dtype != np.int64:
            if not np.issubdtype(a.dtype, np.integer):
                raise ValueError(f"actions must be integers, got dtype {a.dtype}")
            a = a.astype(np.int64)
        obs, rewards, terminated, truncated, final_obs, ended, reset = self._core.step(np.ascontiguousarray(a))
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


def train(algo: str = "ql", seeds: Iterable[int] = range(10), *, threads: Optional[int] = None,
          progress: bool = False, models: bool = True, **options):
    """Train one learner per seed, as ``ftql run --algo ALGO --seeds`` does: every learner, every
    environment (``env="cartpole"``, ``"acrobot"``, default ``"mountaincar"``).

    Options take the study-file names (``alpha``, ``epsilon``, ``k``, ``r_star``, ``action_noise``,
    ``preset``, ``net``, ``total_steps``, ...) and the CLI's validation: a bad name or value raises
    ``ValueError`` naming it. Returns a dict:

    - the per-seed rows, one numpy array per column of ``ftql run --seeds --out`` (``seed``,
      ``first_success_episode``, ``a``, ``b``, ``c`` as a fraction, ``steps_to_first_success``,
      ``total_steps``, ``ft_corrections``, ...; the deep learners add ``episodes``,
      ``gradient_steps``, ``eval_mean_return``, ``eval_success_rate`` and, with
      ``robustness=True``, the suite's columns; NaN = never), also as a pandas DataFrame under
      ``"frame"`` when pandas is installed;
    - the per-episode rows: ``returns`` of shape ``(len(seeds), episodes)`` for the tabular
      learners (the batch engine, many seeds cheaply); ``episode_rows`` (long form: ``seed``,
      ``episode``, ``return``, ``steps``, ``epsilon``, ``success``, ``ft_fired``; a DataFrame as
      ``"episode_frame"`` with pandas) for the deep learners;
    - the trained learners (``models=False`` keeps none, for many seeds): ``models``, each seed's
      network as an :class:`ftql.Model` (deep learners), or ``q_tables``, each seed's final Q
      table as a numpy array of the shape ``ftql run --save-q`` writes (tabular learners; ``ftql
      eval --q-file`` evaluates one saved with ``numpy.save``).

    The GIL is released while learners train; Ctrl-C interrupts between slices of seeds. With
    ``progress=True`` a bar is drawn on stderr.
    """
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("seeds must not be empty")
    if any(s < 0 for s in seeds):
        raise ValueError("seeds must be non-negative ints")
    opts = dict(options)
    opts["algo"] = algo
    out = _core.train(seeds, opts, threads, progress, bool(models))
    if "models" in out:
        out["models"] = [Model(m) for m in out["models"]]
    try:
        import pandas as pd
    except ImportError:
        return out
    skip = {"returns", "episode_rows", "models", "q_tables"}
    out["frame"] = pd.DataFrame({k: v for k, v in out.items() if k not in skip})
    if "episode_rows" in out:
        out["episode_frame"] = pd.DataFrame(out["episode_rows"])
    return out


def _as_obs_batch(obs, dim: int) -> tuple[np.ndarray, bool]:
    """``obs`` as a C-contiguous ``(n, dim)`` float32 array, and whether it was one observation."""
    a = np.asarray(obs)
    if not (np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)):
        raise ValueError(f"observations must be numbers, got dtype {a.dtype}")
    single = a.ndim == 1
    if single:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != dim:
        raise ValueError(f"observations must have shape ({dim},) or (n, {dim}), got {np.asarray(obs).shape}")
    a = np.ascontiguousarray(a, dtype=np.float32)
    if not np.isfinite(a).all():
        raise ValueError("observations must be finite")
    return a, single


class Model:
    """A trained deep learner: its network, every option, the environment and the seed.

    Made by :func:`ftql.train` (``out["models"]``), read by :func:`ftql.load` from a file that
    ``ftql run --save-model`` or :meth:`save` wrote (safetensors, readable with
    ``safetensors.numpy.load_file`` and ``safetensors.torch.load_file``).

    - :meth:`predict` acts as Stable-Baselines3's ``predict(obs, deterministic=True)``: greedy
      actions, for one observation or a batch, returned with ``None`` as the state;
    - :meth:`q_values`: the network's Q values (C51: the means of its distributions);
    - :meth:`evaluate`: the greedy evaluation of ``ftql eval`` (the training run's own with the
      defaults);
    - :meth:`to_sb3_state_dict` / :meth:`to_sb3`: the same network as an SB3 ``DQN`` policy.
    """

    def __init__(self, core):
        if not isinstance(core, _core.Model):
            raise ValueError("ftql.Model wraps a trained model: use ftql.train(...)['models'] or ftql.load(path)")
        self._core = core

    def __repr__(self) -> str:
        return repr(self._core)

    env = property(lambda self: self._core.env, doc="The environment's ftql name (``cartpole``).")
    gym_id = property(lambda self: self._core.gym_id, doc="The Gymnasium id (``CartPole-v1``).")
    algo = property(lambda self: self._core.algo, doc="The learner (``dqn``, ``rainbow``, ...).")
    seed = property(lambda self: self._core.seed, doc="The training seed.")
    architecture = property(lambda self: self._core.architecture, doc="``4-256-256-2`` and parts.")
    metadata = property(lambda self: self._core.metadata, doc="The file's metadata (strings).")
    train_eval = property(lambda self: self._core.train_eval,
                          doc="The training run's final evaluation (a dict), or None.")

    @property
    def config(self) -> dict:
        """Every option of the training run (the file's ``config``)."""
        import json
        return json.loads(self._core.config)

    @property
    def observation_dim(self) -> int:
        return self._core.obs_dim

    @property
    def n_actions(self) -> int:
        return self._core.n_actions

    def q_values(self, observation) -> np.ndarray:
        """Q values, float32: ``(n_actions,)`` for one observation, ``(n, n_actions)`` for a batch."""
        a, single = _as_obs_batch(observation, self.observation_dim)
        q = self._core.q_values(a)
        return q[0] if single else q

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        """Greedy actions as SB3's ``predict(..., deterministic=True)``: ``(actions, None)``, the
        actions an int64 array of shape ``()`` for one observation or ``(n,)`` for a batch."""
        if not deterministic:
            raise ValueError("ftql models act greedily (deterministic=True); exploration is training's")
        a, single = _as_obs_batch(observation, self.observation_dim)
        actions = self._core.predict(a)
        return (actions[0] if single else actions), None

    def evaluate(self, episodes: Optional[int] = None, robustness: Optional[bool] = None,
                 seed: Optional[int] = None, shift: Optional[dict] = None) -> dict:
        """The greedy evaluation of ``ftql eval``: ``episodes`` (default the training run's)
        from the evaluation stream of ``seed`` (default the training seed), in the task with
        ``shift`` applied (``{"force_mag": 8.0}``, the names of ``ftql run --shift``), with the
        robustness suite if ``robustness``. With the defaults it is the training run's final
        evaluation exactly."""
        if seed is not None and (not isinstance(seed, (int, np.integer)) or seed < 0):
            raise ValueError(f"seed must be a non-negative int, got {seed!r}")
        if episodes is not None and (not isinstance(episodes, (int, np.integer)) or not 1 <= episodes <= 1_000_000):
            raise ValueError(f"episodes must be an int in 1..=1000000, got {episodes!r}")
        if shift is not None and not isinstance(shift, dict):
            raise ValueError(f"shift must be a dict of parameter names to values, got {shift!r}")
        return self._core.evaluate(episodes, robustness, seed, shift)

    def tensors(self) -> dict:
        """The named tensors as the file holds them (PyTorch's ``[out, in]`` weights): ``trunk.{i}``,
        then ``head`` or (dueling) ``value`` and ``advantage``, each ``.weight`` and ``.bias``."""
        return self._core.tensors()

    def save(self, path) -> None:
        """Write the model as a safetensors file (atomically); :func:`ftql.load` reads it."""
        self._core.save(str(path))

    def sb3_policy_kwargs(self) -> dict:
        """The ``policy_kwargs`` of an SB3 ``DQN("MlpPolicy", ...)`` whose network this model fills."""
        return {"net_arch": list(self.config["net"])}

    def to_sb3_state_dict(self) -> dict:
        """This network as the ``state_dict`` of an SB3 ``DQN`` policy (numpy float32 arrays, keys
        ``q_net.q_net.{2i}.weight`` / ``.bias`` and the same under ``q_net_target``), so that
        ``sb3_model.policy.load_state_dict({k: torch.as_tensor(v) for k, v in d.items()})``
        makes SB3 act as ftql's network. The mapping (README, "Models"):

        - hidden layer ``i`` -> ``q_net.q_net.{2i}`` (SB3's ``nn.Sequential`` puts a ReLU between);
          the head -> ``q_net.q_net.{2n}``;
        - a dueling head ``Q = V + A - mean(A)`` is linear in the last hidden layer, so it folds
          into one layer: ``W = w_v + W_a - mean_a W_a``, ``b = b_v + b_a - mean(b_a)`` (in
          float64, then float32);
        - ``obs_scale="unit"`` folds into the first layer; noisy nets give their mean weights
          (what ftql evaluates);
        - C51 (``rainbow``) has no SB3 ``DQN`` counterpart and raises ``ValueError``.

        PyTorch sums in another order than ftql's kernel, so Q values agree to float32 rounding
        and greedy actions agree except where two actions' values are within it.
        """
        cfg = self.config
        if cfg.get("c51"):
            raise ValueError("a C51 model (distributional head, e.g. rainbow) has no SB3 DQN counterpart: "
                             "SB3's DQN outputs one value per action")
        t = self.tensors()
        hidden = len(cfg["net"])
        layers = [(t[f"trunk.{i}.weight"].astype(np.float64), t[f"trunk.{i}.bias"].astype(np.float64))
                  for i in range(hidden)]
        if cfg.get("dueling"):
            wv, bv = t["value.weight"].astype(np.float64), t["value.bias"].astype(np.float64)
            wa, ba = t["advantage.weight"].astype(np.float64), t["advantage.bias"].astype(np.float64)
            head = (wv + wa - wa.mean(axis=0, keepdims=True), bv + ba - ba.mean())
        else:
            head = (t["head.weight"].astype(np.float64), t["head.bias"].astype(np.float64))
        layers.append(head)
        box = self._core.obs_box
        if box is not None:
            lo, hi = (np.asarray(v, dtype=np.float64) for v in box)
            scale = 2.0 / (hi - lo)
            shift = -lo * scale - 1.0
            w0, b0 = layers[0]
            layers[0] = (w0 * scale[None, :], b0 + w0 @ shift)
        d = {}
        for prefix in ("q_net", "q_net_target"):
            for i, (w, b) in enumerate(layers):
                d[f"{prefix}.q_net.{2 * i}.weight"] = w.astype(np.float32)
                d[f"{prefix}.q_net.{2 * i}.bias"] = b.astype(np.float32)
        return d

    def to_sb3(self, env=None, **dqn_kwargs):
        """An SB3 ``DQN`` whose online and target networks are this model's (needs
        stable-baselines3 and torch): ``env`` defaults to ``gymnasium.make(self.gym_id)``. Its
        ``predict(obs, deterministic=True)`` takes ftql's greedy actions."""
        try:
            import torch
            from stable_baselines3 import DQN
        except ImportError as e:
            raise ImportError("Model.to_sb3 needs stable-baselines3 and torch (pip install stable-baselines3)") from e
        if env is None:
            env = gym.make(self.gym_id)
        kwargs = dict(policy_kwargs=self.sb3_policy_kwargs(), device="cpu")
        kwargs.update(dqn_kwargs)
        model = DQN("MlpPolicy", env, **kwargs)
        sd = {k: torch.as_tensor(v) for k, v in self.to_sb3_state_dict().items()}
        model.policy.load_state_dict(sd)
        return model


def load(path, env: Optional[str] = None) -> Model:
    """Read a model file (``ftql run --save-model``, :meth:`Model.save`). With ``env`` (``"cartpole"``
    or ``"CartPole-v1"``), a model of another environment is refused. A file that is truncated,
    not safetensors, not ftql's or of another architecture raises ``ValueError``."""
    m = Model(_core.load_model(str(path)))
    if env is not None and env not in (m.env, m.gym_id, f"ftql/{m.gym_id}"):
        raise ValueError(f"{path}: the model was trained on {m.gym_id}, not {env}")
    return m


def study(path, *, seeds: Optional[int] = None, threads: Optional[int] = None, progress: bool = False):
    """Run a study file (``studies/*.toml``) as ``ftql study`` does, without writing files.

    Returns ``rows`` (``variant``, ``seed``, ``first_success_episode``, ``a``, ``re_success``; NaN =
    never) and ``stats``, the report's tidy table (``variant, metric, statistic, value``), each as a
    dict of columns, or as pandas DataFrames when pandas is installed. A bad file raises
    ``ValueError`` naming the key; Ctrl-C interrupts between variants.
    """
    out = _core.study(str(path), seeds, threads, progress)
    stats = out.pop("stats")
    stats["value"] = np.array([float(v) if v != "" else np.nan for v in stats["value"]])
    rows = {k: (np.array(v) if k == "variant" else v) for k, v in out.items()}
    try:
        import pandas as pd
    except ImportError:
        return {"rows": rows, "stats": stats}
    return {"rows": pd.DataFrame(rows), "stats": pd.DataFrame(stats)}


gym.register(id="ftql/MountainCar-v0", entry_point="ftql:MountainCarEnv", max_episode_steps=200,
             reward_threshold=-110.0, vector_entry_point="ftql:MountainCarVectorEnv")
gym.register(id="ftql/CartPole-v1", entry_point="ftql:CartPoleEnv", max_episode_steps=500,
             reward_threshold=475.0, vector_entry_point="ftql:CartPoleVectorEnv")
gym.register(id="ftql/Acrobot-v1", entry_point="ftql:AcrobotEnv", max_episode_steps=500,
             reward_threshold=-100.0, vector_entry_point="ftql:AcrobotVectorEnv")
