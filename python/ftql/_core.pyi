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

class Model:
    env: str
    gym_id: str
    algo: str
    seed: int
    architecture: str
    obs_dim: int
    n_actions: int
    config: str
    metadata: dict[str, str]
    train_eval: Optional[dict]
    obs_box: Optional[tuple[list[float], list[float]]]
    @staticmethod
    def from_bytes(data: bytes) -> "Model": ...
    def to_bytes(self) -> bytes: ...
    def save(self, path: str) -> None: ...
    def q_values(self, obs: npt.NDArray[np.float32]) -> npt.NDArray[np.float32]: ...
    def predict(self, obs: npt.NDArray[np.float32]) -> npt.NDArray[np.int64]: ...
    def evaluate(self, episodes: Optional[int] = None, robustness: Optional[bool] = None,
                 seed: Optional[int] = None, shift: Optional[dict] = None) -> dict: ...
    def tensors(self) -> dict[str, npt.NDArray[np.float32]]: ...

def load_model(path: str) -> Model: ...

def train(seeds: list[int], options: dict, threads: Optional[int] = None,
          progress: bool = False) -> dict: ...

def study(path: str, seeds: Optional[int] = None, threads: Optional[int] = None,
          progress: bool = False) -> dict: ...
