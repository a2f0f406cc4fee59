"""The package built from the Rust registry: every task registered as Gymnasium registers its id
(compared with Gymnasium's own registrations), the registration making the registry's task, the
vector entry point of every task equal to ``SyncVectorEnv`` of its single env, generic classes that
work for a task without named ones, and no task name or action count written into the package's
code (python/ftql, python/src)."""

import ast
import copy
import pickle
import re
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import ftql

NAMES = ftql._core.env_names()
INFO = {n: ftql._core.env_info(n) for n in NAMES}
PACKAGE = Path(__file__).resolve().parents[1]


def test_the_registered_ids_are_the_registrys():
    ours = [i for i in gym.registry if i.startswith("ftql/")]
    assert ours == ["ftql/" + INFO[n]["gym_id"] for n in NAMES]
    assert len(set(ours)) == len(NAMES) > 0


@pytest.mark.parametrize("name", NAMES)
def test_every_registration_is_gymnasiums(name):
    gym_id = INFO[name]["gym_id"]
    ours = gym.spec("ftql/" + gym_id)
    assert ours.max_episode_steps == INFO[name]["max_episode_steps"]
    assert ours.reward_threshold == INFO[name]["reward_threshold"]
    assert (ours.nondeterministic, ours.order_enforce, ours.disable_env_checker) == (False, True, False)
    assert ours.additional_wrappers == ()
    assert ours.entry_point.startswith("ftql:") and ours.vector_entry_point.startswith("ftql:")
    if gym_id not in gym.registry:
        return
    ref = gym.spec(gym_id)
    assert ours.max_episode_steps == ref.max_episode_steps
    assert ours.reward_threshold == ref.reward_threshold
    assert ours.kwargs == ref.kwargs
    # The same class name as Gymnasium's entry point (CartPoleEnv, FrozenLakeEnv for FrozenLake8x8).
    assert ours.entry_point.split(":")[1] == ref.entry_point.split(":")[1]
    assert ours.vector_entry_point.split(":")[1] == ref.entry_point.split(":")[1][:-3] + "VectorEnv"


@pytest.mark.parametrize("name", NAMES)
def test_the_registration_makes_the_registrys_task(name):
    env = gym.make("ftql/" + INFO[name]["gym_id"]).unwrapped
    made = {k: v for k, v in env._core.fields.items() if k != "name"}
    want = {k: v for k, v in ftql._core.EnvCore(name).fields.items() if k != "name"}
    assert made == want
    info = INFO[name]
    assert env.action_space == gym.spaces.Discrete(info["n_actions"])
    if info["observation_kind"] == "discrete":
        assert env.observation_space == gym.spaces.Discrete(info["observation_n"])
    else:
        assert env.observation_space == gym.spaces.Box(np.array(info["observation_low"], np.float32),
                                                       np.array(info["observation_high"], np.float32))


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("autoreset", ["next_step", "same_step"])
def test_every_vector_entry_point_equals_sync_vector_env_of_its_single_env(name, autoreset):
    n, gym_id = 5, "ftql/" + INFO[name]["gym_id"]
    limit = {"max_episode_steps": 40}  # short, so that every task ends within the steps
    am = gym.vector.AutoresetMode.NEXT_STEP if autoreset == "next_step" else gym.vector.AutoresetMode.SAME_STEP
    ours = gym.make_vec(gym_id, num_envs=n, vectorization_mode="vector_entry_point", autoreset_mode=autoreset,
                        **limit)
    theirs = gym.vector.SyncVectorEnv([lambda: gym.make(gym_id, **limit) for _ in range(n)], autoreset_mode=am)
    assert ours.observation_space == theirs.observation_space
    assert ours.action_space == theirs.action_space
    o1, _ = ours.reset(seed=3)
    o2, _ = theirs.reset(seed=3)
    assert o1.dtype == o2.dtype and o1.tobytes() == o2.tobytes()
    rng = np.random.default_rng(0)
    ends = 0
    for _ in range(120):
        a = rng.integers(0, INFO[name]["n_actions"], size=n)
        r1, r2 = ours.step(a), theirs.step(a)
        assert r1[0].dtype == r2[0].dtype and r1[0].tobytes() == r2[0].tobytes()
        for x, y in zip(r1[1:4], r2[1:4]):
            assert x.dtype == y.dtype and np.array_equal(x, y)
        ends += int((r1[2] | r1[3]).sum())
    assert ends > 0


@pytest.mark.parametrize("name", NAMES)
def test_a_task_without_named_classes_gets_working_generic_ones(name):
    single = ftql._generic_env(name)
    check_env(single(), skip_render_check=True)
    generic, named = single(), gym.make("ftql/" + INFO[name]["gym_id"]).unwrapped
    o1, _ = generic.reset(seed=5)
    o2, _ = named.reset(seed=5)
    rng = np.random.default_rng(1)
    for _ in range(60):
        # Acrobot's named reset observation is numpy's float32 trig, the generic one the library's.
        np.testing.assert_allclose(o1, o2, rtol=0, atol=1e-6)
        a = int(rng.integers(INFO[name]["n_actions"]))
        (o1, r1, t1, _, _), (o2, r2, t2, _, _) = generic.step(a), named.step(a)
        assert (r1, t1) == (r2, t2) and type(r1) is type(r2)
        if t1:
            break
    vector = ftql._generic_vector_env(single)(3, mode="fast")
    obs, _ = vector.reset(seed=0)
    assert obs.shape == vector.observation_space.shape
    out = vector.step(np.zeros(3, dtype=np.int64))
    assert vector.observation_space.contains(out[0])


@pytest.mark.parametrize("name", NAMES)
def test_a_single_env_copies_and_pickles(name):
    env = gym.make("ftql/" + INFO[name]["gym_id"]).unwrapped
    env.reset(seed=2)
    twin, again = copy.deepcopy(env), pickle.loads(pickle.dumps(env))
    for a in [0, 1, 1, 0]:
        out = env.step(a)
        for other in (twin, again):
            got = other.step(a)
            np.testing.assert_array_equal(got[0], out[0])
            assert got[1:4] == out[1:4] and got[4].keys() == out[4].keys()


def _python_strings(path: Path) -> list[str]:
    """The string constants of a module's code: not docstrings, nor ``doc=`` arguments."""
    tree = ast.parse(path.read_text())
    docs = set()
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr):
            docs.add(id(body[0].value))
        if isinstance(node, ast.keyword) and node.arg == "doc":
            docs.add(id(node.value))
    return [n.value for n in ast.walk(tree)
            if isinstance(n, ast.Constant) and isinstance(n.value, str) and id(n) not in docs]


def _rust_code(path: Path) -> str:
    """A Rust file without its comments."""
    return "\n".join(re.sub(r"(^|\s)//.*$", "", line) for line in path.read_text().splitlines())


def test_no_task_name_or_action_count_is_written_in_the_package():
    words = {n for n in NAMES} | {INFO[n]["gym_id"] for n in NAMES}
    named = re.compile(r"(?<![A-Za-z0-9_])(" + "|".join(map(re.escape, sorted(words, key=len, reverse=True)))
                       + r")(?![A-Za-z0-9_])")
    # Action lists and ranges written out: "0, 1, 2", "0..=2", "0..3".
    actions = re.compile(r"\b0, 1\b|\b0\s*\.\.=?\s*\d+\b")
    modules = sorted((PACKAGE / "ftql").glob("*.py"))
    sources = sorted((PACKAGE / "src").glob("*.rs"))
    assert modules and sources
    for path in modules:
        for s in _python_strings(path):
            assert not named.search(s) and not actions.search(s), (path.name, s)
        for call in ast.walk(ast.parse(path.read_text())):
            if isinstance(call, ast.Call) and getattr(call.func, "attr", getattr(call.func, "id", "")) == "Discrete":
                assert not any(isinstance(a, ast.Constant) for a in call.args), (path.name, ast.unparse(call))
    for path in sources:
        code = _rust_code(path)
        for lit in re.findall(r'"(?:\\.|[^"\\])*"', code):
            assert not named.search(lit), (path.name, lit)
        # The registry's variants are reached through with_env!, never one by one.
        assert not re.search(r"EnvKind::(?!ALL\b|names\b|discrete_names\b)[A-Z]\w*", code), path.name
        assert not actions.search(re.sub(r'"(?:\\.|[^"\\])*"', '""', code)), path.name
