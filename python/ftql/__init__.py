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

The single envs follow ``gymnasium.envs.classic_control`` and ``gymnasium.envs.toy_text`` (the
library's step, C library cos, Gymnasium's own seeding and draws through ``self.np_random``); the
vector envs run on ftql's batch engine with numpy's PCG64 reproduced in Rust, so
``reset(seed=s)`` seeds sub-env ``i`` with ``s + i`` exactly as ``gymnasium.vector.SyncVectorEnv``
does. Every task of the Rust registry (``ftql._core.env_names()``) is registered as
``ftql/<Gymnasium id>`` with its registration data (time limit, ``reward_threshold``, keyword
arguments) from the registry; a task that no named class serves gets generic classes.

The package is split by concept, and everything is re-exported here:

- :mod:`ftql.envs`: the single environments of MountainCar, CartPole and Acrobot;
- :mod:`ftql.toy_text`: FrozenLake, CliffWalking and Taxi;
- :mod:`ftql.vector`: the vector environments;
- ``ftql._registry``: the registry's data, and which class serves which task;
- :mod:`ftql.training`: :func:`train` and :func:`study`;
- :mod:`ftql.models`: :class:`Model` and :func:`load`.
"""

from __future__ import annotations

from . import _cpu

# Before anything touches the extension's vectorised code: ImportError, not SIGILL.
_cpu.check()

import gymnasium as gym  # noqa: E402

from . import _core, _registry, render  # noqa: E402
from .envs import AcrobotEnv, CartPoleEnv, MountainCarEnv, _ClassicEnv  # noqa: E402
from .models import Model, load  # noqa: E402
from .toy_text import CliffWalkingEnv, FrozenLakeEnv, TaxiEnv, _ToyText  # noqa: E402
from .training import study, train  # noqa: E402
from .vector import (  # noqa: E402
    AcrobotVectorEnv,
    CartPoleVectorEnv,
    CliffWalkingVectorEnv,
    FrozenLakeVectorEnv,
    MountainCarVectorEnv,
    TaxiVectorEnv,
    _RegistryVectorEnv,
    _ToyTextVectorEnv,
)

__all__ = ["MountainCarEnv", "MountainCarVectorEnv", "CartPoleEnv", "AcrobotEnv", "CartPoleVectorEnv",
           "AcrobotVectorEnv", "FrozenLakeEnv", "CliffWalkingEnv", "TaxiEnv", "FrozenLakeVectorEnv",
           "CliffWalkingVectorEnv", "TaxiVectorEnv", "Model", "train", "load",
           "study", "__version__"]
__version__ = _core.__version__


def _generic_env(name: str) -> type:
    """A single env class for task ``name`` of the registry, which no named class serves: the
    toy-text or continuous-state generic one, named after its Gymnasium id."""
    base = _ToyText if _registry.INFO[name]["toy_text"] else _ClassicEnv
    # Gymnasium's renderer draws a task that Gymnasium has; one of the library alone renders nothing.
    modes = base.metadata["render_modes"] if render.gymnasium_spec(name) else []
    return type(_registry.gym_base(name).replace("-", "_") + "Env", (base,),
                {"_task": name, "__module__": __name__, "metadata": {**base.metadata, "render_modes": modes},
                 "__doc__": f"{_registry.INFO[name]['gym_id']} of the registry, keyword arguments its parameters."})


def _generic_vector_env(single: type) -> type:
    """The vector env class of the single env class ``single``."""
    base = _ToyTextVectorEnv if issubclass(single, _ToyText) else _RegistryVectorEnv
    return type(single.__name__[:-len("Env")] + "VectorEnv", (base,),
                {"_single": single, "__module__": __name__,
                 "__doc__": f"``num_envs`` sub-envs of :class:`{single.__name__}` on ftql's vector core."})


# Every task of the Rust registry, registered as Gymnasium registers its id, from the registry's
# data: the named classes that serve it (with its family's keyword arguments: FrozenLake8x8-v1 is
# FrozenLakeEnv(map_name="8x8")), or generic ones made here, so a new task needs no line here.
for _name, _info in _registry.INFO.items():
    _single = _registry.serving(_name) or _generic_env(_name)
    _vector_name = _single.__name__[:-len("Env")] + "VectorEnv"
    _vector = globals().get(_vector_name) or _generic_vector_env(_single)
    for _cls in (_single, _vector):
        if _cls.__name__ not in globals():
            globals()[_cls.__name__] = _cls
            __all__.append(_cls.__name__)
    gym.register(id="ftql/" + _info["gym_id"], entry_point=f"{__name__}:{_single.__name__}",
                 max_episode_steps=_info["max_episode_steps"], reward_threshold=_info["reward_threshold"],
                 kwargs=_single._registration_kwargs(_name), vector_entry_point=f"{__name__}:{_vector.__name__}")
del _name, _info, _single, _vector_name, _vector, _cls
