"""Type stubs of the ftql package's public API."""

from typing import Any, Iterable, Optional, SupportsFloat

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium.vector import AutoresetMode, VectorEnv

__version__: str

class MountainCarEnv(gym.Env[npt.NDArray[np.float32], int]):
    goal_velocity: float
    state: Optional[npt.NDArray[np.float64]]
    def __init__(self, render_mode: Optional[str] = None, goal_velocity: float = 0) -> None: ...
    def step(self, action: int) -> tuple[npt.NDArray[np.float32], SupportsFloat, bool, bool, dict[str, Any]]: ...
    def reset(self, *, seed: Optional[int] = None,
              options: Optional[dict[str, Any]] = None) -> tuple[npt.NDArray[np.float32], dict[str, Any]]: ...

class CartPoleEnv(gym.Env[npt.NDArray[np.float32], int]):
    state: Optional[npt.NDArray[np.float64]]
    def __init__(self, render_mode: Optional[str] = None) -> None: ...
    def step(self, action: int) -> tuple[npt.NDArray[np.float32], SupportsFloat, bool, bool, dict[str, Any]]: ...
    def reset(self, *, seed: Optional[int] = None,
              options: Optional[dict[str, Any]] = None) -> tuple[npt.NDArray[np.float32], dict[str, Any]]: ...

class AcrobotEnv(gym.Env[npt.NDArray[np.float32], int]):
    state: Optional[npt.NDArray[np.float64]]
    def __init__(self, render_mode: Optional[str] = None) -> None: ...
    def step(self, action: int) -> tuple[npt.NDArray[np.float32], SupportsFloat, bool, bool, dict[str, Any]]: ...
    def reset(self, *, seed: Optional[int] = None,
              options: Optional[dict[str, Any]] = None) -> tuple[npt.NDArray[np.float32], dict[str, Any]]: ...

class MountainCarVectorEnv(VectorEnv):
    num_envs: int
    mode: str
    def __init__(self, num_envs: int, mode: str = "exact", autoreset_mode: str | AutoresetMode = "next_step",
                 goal_velocity: float = 0, max_episode_steps: int = 200,
                 render_mode: Optional[str] = None, copy: bool = True) -> None: ...
    def reset(self, *, seed: Optional[int] = None,
              options: Optional[dict[str, Any]] = None) -> tuple[npt.NDArray[np.float32], dict[str, Any]]: ...
    def step(self, actions: npt.ArrayLike) -> tuple[
        npt.NDArray[np.float32], npt.NDArray[np.float64], npt.NDArray[np.bool_], npt.NDArray[np.bool_],
        dict[str, Any]]: ...

def train(algo: str = "ql", seeds: Iterable[int] = ..., *, threads: Optional[int] = None,
          progress: bool = False, **options: Any) -> dict[str, Any]: ...

def study(path: Any, *, seeds: Optional[int] = None, threads: Optional[int] = None,
          progress: bool = False) -> dict[str, Any]: ...
