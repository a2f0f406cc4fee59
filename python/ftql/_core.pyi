"""Type stubs of ftql._core, the PyO3 layer under the ftql package."""

from typing import Optional

import numpy as np
import numpy.typing as npt

__version__: str

def step_car(position: float, velocity: float, action: int) -> tuple[float, float]: ...

def step_classic(env: str, state: list[float], action: int) -> tuple[list[float], bool, list[float]]: ...

class VectorCore:
    num_envs: int
    def __init__(self, num_envs: int, fast: bool, same_step: bool, goal_velocity: float,
                 max_episode_steps: int) -> None: ...
    def reset(self, seed: Optional[int] = None, low: Optional[float] = None,
              high: Optional[float] = None) -> npt.NDArray[np.float32]: ...
    def step(self, actions: npt.NDArray[np.int64], copy: bool = True) -> tuple[
        npt.NDArray[np.float32], npt.NDArray[np.float64], npt.NDArray[np.bool_], npt.NDArray[np.bool_],
        Optional[npt.NDArray[np.float32]], Optional[npt.NDArray[np.bool_]]]: ...

def train(seeds: list[int], options: dict, threads: Optional[int] = None,
          progress: bool = False) -> dict[str, npt.NDArray]: ...

def study(path: str, seeds: Optional[int] = None, threads: Optional[int] = None,
          progress: bool = False) -> dict: ...
