"""ftql from Python: Gymnasium-exact MountainCar-v0, CartPole-v1, Acrobot-v1 and the toy-text
tasks (FrozenLake, CliffWalking, Taxi), vector envs at
SIMD speed, every learner, and trained models you can keep.

>>> import gymnasium as gym, ftql
>>> env = gym.make("ftql/CartPole-v1")              # bit for bit gymnasium.make("CartPole-v1")
>>> obs, info = env.reset(seed=0)
>>> venv = ftql.AcrobotVectorEnv(1024, mode="fast")
>>> obs, info = venv.reset(seed=0)
>>> rows = ftql.train(algo="ql", seeds=range(8), episodes=500)
>>> out = ftql.train("dqn", [0], env="cartpole", total_steps=2000, net=[16])
>>> actions, _ = out["models"][0].predict(env.reset(seed=1)[0])  # greedy, as SB3's predict

The single envs follow ``gymnasium.envs.classic_control`` (C library cos, Gymnasium's own seeding
through ``self.np_random``); the vector envs run on ftql's batch engine with numpy's PCG64
reproduced in Rust, so ``reset(seed=s)`` seeds sub-env ``i`` with ``s + i`` exactly as
``gymnasium.vector.SyncVectorEnv`` does.

The package is split by concept, and everything is re-exported here:

- :mod:`ftql.envs`: the single environments;
- :mod:`ftql.toy_text`: FrozenLake, CliffWalking and Taxi;
- :mod:`ftql.vector`: the vector environments;
- :mod:`ftql.training`: :func:`train` and :func:`study`;
- :mod:`ftql.models`: :class:`Model` and :func:`load`.
"""

from __future__ import annotations

from . import _cpu

# Before anything touches the extension's vectorised code: ImportError, not SIGILL.
_cpu.check()

import gymnasium as gym  # noqa: E402

from . import _core  # noqa: E402
from .envs import AcrobotEnv, CartPoleEnv, MountainCarEnv  # noqa: E402
from .models import Model, load  # noqa: E402
from .toy_text import CliffWalkingEnv, FrozenLakeEnv, TaxiEnv  # noqa: E402
from .training import study, train  # noqa: E402
from .vector import (  # noqa: E402
    AcrobotVectorEnv,
    CartPoleVectorEnv,
    CliffWalkingVectorEnv,
    FrozenLakeVectorEnv,
    MountainCarVectorEnv,
    TaxiVectorEnv,
)

__all__ = ["MountainCarEnv", "MountainCarVectorEnv", "CartPoleEnv", "AcrobotEnv", "CartPoleVectorEnv",
           "AcrobotVectorEnv", "FrozenLakeEnv", "CliffWalkingEnv", "TaxiEnv", "FrozenLakeVectorEnv",
           "CliffWalkingVectorEnv", "TaxiVectorEnv", "Model", "train", "load",
           "study", "__version__"]
__version__ = _core.__version__

gym.register(id="ftql/MountainCar-v0", entry_point="ftql:MountainCarEnv", max_episode_steps=200,
             reward_threshold=-110.0, vector_entry_point="ftql:MountainCarVectorEnv")
gym.register(id="ftql/CartPole-v1", entry_point="ftql:CartPoleEnv", max_episode_steps=500,
             reward_threshold=475.0, vector_entry_point="ftql:CartPoleVectorEnv")
gym.register(id="ftql/Acrobot-v1", entry_point="ftql:AcrobotEnv", max_episode_steps=500,
             reward_threshold=-100.0, vector_entry_point="ftql:AcrobotVectorEnv")
# The toy-text tasks, registered as Gymnasium registers them (docs#toy-text).
gym.register(id="ftql/FrozenLake-v1", entry_point="ftql:FrozenLakeEnv", kwargs={"map_name": "4x4"},
             max_episode_steps=100, reward_threshold=0.70, vector_entry_point="ftql:FrozenLakeVectorEnv")
gym.register(id="ftql/FrozenLake8x8-v1", entry_point="ftql:FrozenLakeEnv", kwargs={"map_name": "8x8"},
             max_episode_steps=200, reward_threshold=0.85, vector_entry_point="ftql:FrozenLakeVectorEnv")
gym.register(id="ftql/CliffWalking-v1", entry_point="ftql:CliffWalkingEnv",
             vector_entry_point="ftql:CliffWalkingVectorEnv")
gym.register(id="ftql/CliffWalkingSlippery-v1", entry_point="ftql:CliffWalkingEnv",
             kwargs={"is_slippery": True}, vector_entry_point="ftql:CliffWalkingVectorEnv")
gym.register(id="ftql/Taxi-v4", entry_point="ftql:TaxiEnv", reward_threshold=8, max_episode_steps=200,
             vector_entry_point="ftql:TaxiVectorEnv")
