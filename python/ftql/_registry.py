"""The Rust registry as the package sees it: every task's data (``ftql._core.env_info``, in the
registry's order), and which class serves which task.

A named class (``CartPoleEnv``, ``FrozenLakeEnv``, ...) serves the task its name gives by
Gymnasium's convention, the Gymnasium id before its version (``CartPoleEnv``: ``CartPole-v1``),
and that task's *family*: the tasks whose id extends it with the same parameters
(``FrozenLake8x8-v1``, ``CliffWalkingSlippery-v1``), made by keyword arguments. A task that no
named class serves gets generic classes (``ftql/__init__.py``), so a task added to the Rust
registry needs no Python line.
"""

from __future__ import annotations

from typing import Optional

from . import _core

INFO: dict[str, dict] = {name: _core.env_info(name) for name in _core.env_names()}
# Task name -> the named single-env class that serves it, filled by ``@named``.
NAMED: dict[str, type] = {}


def gym_base(name: str) -> str:
    """The task's Gymnasium id before its version (``FrozenLake8x8`` of ``FrozenLake8x8-v1``)."""
    return INFO[name]["gym_id"].rsplit("-v", 1)[0]


def named(cls: type) -> type:
    """Class decorator: ``cls`` serves the task its name gives (``<id before the version>Env``),
    kept as ``cls._task``."""
    task = next((n for n in INFO if gym_base(n) + "Env" == cls.__name__), None)
    if task is None:
        raise ImportError(f"{cls.__name__} names no task of the registry: "
                          f"{', '.join(INFO[n]['gym_id'] for n in INFO)}")
    cls._task = task
    NAMED[task] = cls
    return cls


def serving(name: str) -> Optional[type]:
    """The named class that serves task ``name``: the one whose task's id is the longest start of
    ``name``'s with the same parameters; ``None`` when none does."""
    fits = [t for t in NAMED if gym_base(name).startswith(gym_base(t))
            and INFO[t]["params"].keys() == INFO[name]["params"].keys()]
    return NAMED[max(fits, key=lambda t: len(gym_base(t)))] if fits else None


def members(cls: type) -> list[str]:
    """The tasks ``cls`` serves, in the registry's order."""
    return [n for n in INFO if serving(n) is cls]
