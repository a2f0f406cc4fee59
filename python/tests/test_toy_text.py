"""The toy-text tasks from Python: ``gymnasium.make("ftql/...")`` against Gymnasium's own, every
observation, reward (value and type), flag and ``info`` (``prob``, Taxi's ``action_mask``) equal
over seeded episodes of random actions, ``env.P`` equal to Gymnasium's, ``check_env`` passing, and
bad arguments refused with ValueError (docs#toy-text)."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import ftql

VARIANTS = [
    ("FrozenLake-v1", {}),
    ("FrozenLake-v1", {"is_slippery": False}),
    ("FrozenLake-v1", {"success_rate": 0.75, "reward_schedule": (2.0, -1.0, -0.01)}),
    ("FrozenLake8x8-v1", {}),
    ("CliffWalking-v1", {}),
    ("CliffWalkingSlippery-v1", {}),
    ("Taxi-v4", {}),
    ("Taxi-v4", {"is_rainy": True, "rainy_probability": 0.6}),
]


def same_info(a, b):
    assert a.keys() == b.keys()
    for k in a:
        if isinstance(a[k], np.ndarray):
            assert a[k].dtype == b[k].dtype
            np.testing.assert_array_equal(a[k], b[k])
        else:
            assert a[k] == b[k] and type(a[k]) is type(b[k]), (k, a[k], b[k])


@pytest.mark.parametrize("env_id,kwargs", VARIANTS)
def test_bit_for_bit_against_gymnasium(env_id, kwargs):
    ends = set()
    for seed in range(6):
        ref, ours = gym.make(env_id, **kwargs), gym.make("ftql/" + env_id, **kwargs)
        o1, i1 = ref.reset(seed=seed)
        o2, i2 = ours.reset(seed=seed)
        assert o1 == o2 and type(o1) is type(o2)
        same_info(i1, i2)
        pick = np.random.default_rng(100 + seed)
        for _ in range(400):
            a = int(pick.integers(ref.action_space.n))
            r1, r2 = ref.step(a), ours.step(a)
            assert r1[0] == r2[0] and type(r1[0]) is type(r2[0])
            assert r1[1] == r2[1] and type(r1[1]) is type(r2[1]), (r1[1], r2[1])
            assert r1[2:4] == r2[2:4]
            same_info(r1[4], r2[4])
            if r1[2] or r1[3]:
                ends.add("terminated" if r1[2] else "truncated")
                break
    # Random walks rarely cross the cliff (it has no time limit); the others end within 400 steps.
    assert ends or env_id.startswith("CliffWalking"), "episodes end"


@pytest.mark.parametrize("kwargs", [{"fickle_passenger": True},
                                    {"fickle_passenger": True, "fickle_probability": 1.0, "is_rainy": True}])
def test_a_fickle_passenger_is_gymnasiums(kwargs):
    # Picking the passenger up whenever that is legal, so that the destination changes happen.
    changes = 0
    for seed in range(8):
        ref, ours = gym.make("Taxi-v4", **kwargs), gym.make("ftql/Taxi-v4", **kwargs)
        o1, i1 = ref.reset(seed=seed)
        o2, i2 = ours.reset(seed=seed)
        assert o1 == o2
        same_info(i1, i2)
        pick = np.random.default_rng(200 + seed)
        for _ in range(200):
            a = 4 if i1["action_mask"][4] else int(pick.integers(6))
            r1, r2 = ref.step(a), ours.step(a)
            assert r1[:4] == r2[:4] and type(r1[0]) is type(r2[0])
            same_info(r1[4], r2[4])
            changes += ref.unwrapped.decode(r1[0])[3] != ref.unwrapped.decode(o1)[3]
            o1, i1 = r1[0], r1[4]
            if r1[2] or r1[3]:
                break
    assert changes > 0


@pytest.mark.parametrize("env_id,kwargs", VARIANTS)
def test_the_model_is_gymnasiums_env_p(env_id, kwargs):
    ref = gym.make(env_id, **kwargs).unwrapped.P
    ours = gym.make("ftql/" + env_id, **kwargs).unwrapped.P
    assert ref.keys() == ours.keys()
    for s in ref:
        for a in ref[s]:
            got = [(p, int(n), r, bool(t)) for p, n, r, t in ours[s][a]]
            want = [(p, int(n), r, bool(t)) for p, n, r, t in ref[s][a]]
            assert got == want, (s, a)


@pytest.mark.parametrize("env_id", ["FrozenLake-v1", "FrozenLake8x8-v1", "CliffWalking-v1", "Taxi-v4"])
def test_check_env_and_spaces(env_id):
    env = gym.make("ftql/" + env_id)
    check_env(env.unwrapped, skip_render_check=True)
    ref = gym.make(env_id)
    assert env.observation_space == ref.observation_space
    assert env.action_space == ref.action_space
    assert env.spec.max_episode_steps == ref.spec.max_episode_steps
    assert env.spec.reward_threshold == ref.spec.reward_threshold


@pytest.mark.parametrize("make,match", [
    (lambda: ftql.FrozenLakeEnv(map_name="5x5"), "map_name"),
    (lambda: ftql.FrozenLakeEnv(desc=["SF", "FG"]), "desc"),
    (lambda: ftql.FrozenLakeEnv(success_rate=1.5), "for success_rate: allowed range is 0 <= p <= 1"),
    (lambda: ftql.FrozenLakeEnv(reward_schedule=(1, 0)), "reward_schedule"),
    (lambda: ftql.TaxiEnv(fickle_probability=1.5), "for fickle_probability"),
    (lambda: ftql.TaxiEnv(rainy_probability=-0.1), "for rainy_probability"),
    (lambda: ftql.CliffWalkingEnv(render_mode="rgb"), "render_mode"),
])
def test_bad_arguments_are_value_errors(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_bad_actions_and_seeds():
    env = ftql.TaxiEnv()
    with pytest.raises(gym.error.ResetNeeded):
        env.step(0)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="0..5"):
        env.step(6)
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=-1)
