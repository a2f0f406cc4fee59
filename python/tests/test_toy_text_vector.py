"""The toy-text vector envs against ``gymnasium.vector.SyncVectorEnv`` of Gymnasium's own tasks:
every observation, reward, flag and info (values, dtypes and key order, ``final_obs`` and
``final_info`` in same-step mode) equal over seeded random actions, in both modes and both
autoreset modes (docs#toy-text)."""

import gymnasium as gym
import numpy as np
import pytest

import ftql

VARIANTS = [
    ("FrozenLake-v1", {}),
    ("FrozenLake-v1", {"is_slippery": False}),
    ("FrozenLake8x8-v1", {"success_rate": 0.75, "reward_schedule": (2.0, -1.0, -0.01)}),
    ("CliffWalking-v1", {}),
    ("CliffWalkingSlippery-v1", {}),
    ("Taxi-v4", {}),
    ("Taxi-v4", {"is_rainy": True}),
    ("Taxi-v4", {"fickle_passenger": True}),
    ("Taxi-v4", {"fickle_passenger": True, "is_rainy": True, "fickle_probability": 0.9}),
]


def same(a, b, where=""):
    """Equal values of equal types, recursively; arrays of equal dtype, dicts in equal order."""
    if isinstance(b, tuple):
        assert isinstance(a, tuple) and len(a) == len(b), (where, a, b)
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{where}[{i}]")
    elif isinstance(b, dict):
        assert isinstance(a, dict) and list(a) == list(b), (where, list(a), list(b))
        for k in b:
            same(a[k], b[k], f"{where}.{k}")
    elif isinstance(b, np.ndarray):
        assert isinstance(a, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape, (where, a, b)
        if b.dtype == object:
            for x, y in zip(a, b):
                same(x, y, where + "[]")
        else:
            assert np.array_equal(a, b), (where, a, b)
    else:
        assert type(a) is type(b) and a == b, (where, a, b)


@pytest.mark.parametrize("env_id,kwargs", VARIANTS)
@pytest.mark.parametrize("autoreset", ["next_step", "same_step"])
@pytest.mark.parametrize("mode", ["exact", "fast"])
def test_vector_env_equals_sync_vector_env(env_id, kwargs, autoreset, mode):
    n = 19  # two lane blocks and a scalar tail
    am = gym.vector.AutoresetMode.NEXT_STEP if autoreset == "next_step" else gym.vector.AutoresetMode.SAME_STEP
    # CliffWalking has no time limit; a short one here so that truncations occur too.
    limit = {"max_episode_steps": 30} if env_id.startswith("Cliff") else {}
    theirs = gym.vector.SyncVectorEnv([lambda: gym.make(env_id, **kwargs, **limit) for _ in range(n)],
                                      autoreset_mode=am)
    ours = gym.make_vec("ftql/" + env_id, num_envs=n, vectorization_mode="vector_entry_point",
                        mode=mode, autoreset_mode=autoreset, **kwargs, **limit)
    assert ours.observation_space == theirs.observation_space
    assert ours.action_space == theirs.action_space
    rng = np.random.default_rng(3)
    ends = truncs = changes = 0
    for seed in [0, 77]:
        obs, _ = theirs.reset(seed=seed)
        same(ours.reset(seed=seed), (obs, _), "reset")
        was_reset = np.zeros(n, dtype=bool)
        for _ in range(250):
            a = rng.integers(0, ours.single_action_space.n, size=n)
            r1, r2 = ours.step(a), theirs.step(a)
            same(tuple(r1), tuple(r2), "step")
            ends += int(r2[2].sum())
            truncs += int(r2[3].sum())
            done = r2[2] | r2[3]
            # Taxi: a fickle passenger's new destination changes the state's last field (the
            # destination) within an episode.
            fresh = was_reset | (done if autoreset == "same_step" else False)
            changes += int(((r2[0] % 4 != obs % 4) & ~fresh).sum())
            obs, was_reset = r2[0], (done if autoreset == "next_step" else np.zeros(n, dtype=bool))
    # Autoresets exercised: FrozenLake ends in holes, CliffWalking (whose cliff does not end an
    # episode) on the time limit, Taxi on both.
    assert ends + truncs > n, (ends, truncs)
    if env_id.startswith("Taxi"):
        assert (changes > 0) == bool(kwargs.get("fickle_passenger")), changes


def test_default_time_limits_are_the_registrations():
    rng = np.random.default_rng(0)
    for cls, kwargs, limit in [(ftql.FrozenLakeVectorEnv, {"is_slippery": False}, 100),
                               (ftql.FrozenLakeVectorEnv, {"map_name": "8x8", "is_slippery": False}, 200),
                               (ftql.TaxiVectorEnv, {}, 200)]:
        env = cls(4, **kwargs)
        env.reset(seed=1)
        # Never terminating: FrozenLake's action 0 (left) from the start, Taxi's moves only.
        for t in range(1, limit + 1):
            _, _, term, trunc, _ = env.step(np.zeros(4, dtype=np.int64) if cls is not ftql.TaxiVectorEnv
                                            else rng.integers(0, 4, size=4))
            assert not term.any()
            assert trunc.all() == (t == limit)


def test_bad_arguments_are_value_errors():
    with pytest.raises(ValueError, match="num_envs"):
        ftql.FrozenLakeVectorEnv(0)
    with pytest.raises(ValueError, match="mode"):
        ftql.TaxiVectorEnv(2, mode="quick")
    with pytest.raises(ValueError, match="map_name"):
        ftql.FrozenLakeVectorEnv(2, map_name="5x5")
    with pytest.raises(ValueError, match="for fickle_probability: allowed range is 0 <= p <= 1"):
        ftql.TaxiVectorEnv(2, fickle_passenger=True, fickle_probability=1.5)
    env = ftql.CliffWalkingVectorEnv(2)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="not a valid action"):
        env.step(np.array([0, 4]))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.array([0]))
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=-1)
