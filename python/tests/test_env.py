"""ftql's Gymnasium envs against Gymnasium's own, bit for bit."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import ftql


def test_check_env_passes():
    check_env(ftql.MountainCarEnv(), skip_render_check=True)
    check_env(gym.make("ftql/MountainCar-v0").unwrapped, skip_render_check=True)


def test_registered_like_gymnasiums():
    env = gym.make("ftql/MountainCar-v0")
    ref = gym.make("MountainCar-v0")
    assert env.spec.max_episode_steps == ref.spec.max_episode_steps == 200
    assert env.observation_space == ref.observation_space
    assert env.action_space == ref.action_space
    assert gym.make("ftql/MountainCar-v0", goal_velocity=0.01).unwrapped.goal_velocity == 0.01


def _rollout(env, seed, actions, reseed_every=None):
    out = []
    obs, _ = env.reset(seed=seed)
    out.append(obs.tobytes())
    for t, a in enumerate(actions):
        obs, r, term, trunc, _ = env.step(int(a))
        out.append((obs.tobytes(), r, term, trunc))
        if term or trunc:
            obs, _ = env.reset()  # the generator carries on
            out.append(obs.tobytes())
    return out


@pytest.mark.parametrize("goal_velocity", [0, 0.02])
def test_single_env_equals_gymnasium_bit_for_bit(goal_velocity):
    rng = np.random.default_rng(7)
    for seed in list(range(40)) + [2**32 + 3, 2**64 + 11, 123456789]:
        actions = rng.integers(0, 3, size=700)
        # Pushing right most of the time reaches the goal within the limit now and then.
        actions[rng.random(700) < 0.5] = 2
        ours = _rollout(gym.make("ftql/MountainCar-v0", goal_velocity=goal_velocity), seed, actions)
        theirs = _rollout(gym.make("MountainCar-v0", goal_velocity=goal_velocity), seed, actions)
        assert ours == theirs, f"seed {seed}"


def test_time_limit_truncates_as_gymnasium_even_on_a_terminating_step():
    # Gymnasium's TimeLimit sets truncated on step 200 whatever terminated says.
    env = gym.make("ftql/MountainCar-v0", max_episode_steps=3)
    env.reset(seed=1)
    flags = [env.step(2)[3] for _ in range(3)]
    assert flags == [False, False, True]


def _sync(n, **kw):
    return gym.vector.SyncVectorEnv([lambda: gym.make("MountainCar-v0") for _ in range(n)], **kw)


@pytest.mark.parametrize("mode", ["next_step", "same_step"])
def test_exact_vector_env_equals_sync_vector_env(mode):
    n, steps = 16, 900
    am = gym.vector.AutoresetMode.NEXT_STEP if mode == "next_step" else gym.vector.AutoresetMode.SAME_STEP
    ours = ftql.MountainCarVectorEnv(n, mode="exact", autoreset_mode=mode)
    theirs = _sync(n, autoreset_mode=am)
    assert ours.metadata["autoreset_mode"] == theirs.metadata["autoreset_mode"]
    assert ours.observation_space == theirs.observation_space
    assert ours.action_space == theirs.action_space
    rng = np.random.default_rng(3)
    for seed in [0, 17, 2**40]:
        o1, _ = ours.reset(seed=seed)
        o2, _ = theirs.reset(seed=seed)
        assert o1.tobytes() == o2.tobytes()
        ended = 0
        for _ in range(steps):
            a = np.where(rng.random(n) < 0.6, 2, rng.integers(0, 3, size=n))
            r1 = ours.step(a)
            r2 = theirs.step(a)
            assert r1[0].tobytes() == r2[0].tobytes()
            assert r1[0].dtype == r2[0].dtype == np.float32
            assert np.array_equal(r1[1], r2[1]) and r1[1].dtype == r2[1].dtype
            assert np.array_equal(r1[2], r2[2]) and np.array_equal(r1[3], r2[3])
            ended += int((r1[2] | r1[3]).sum())
            if mode == "same_step" and "_final_obs" in r2[4]:
                assert np.array_equal(r1[4]["_final_obs"], r2[4]["_final_obs"])
                for i in np.flatnonzero(r2[4]["_final_obs"]):
                    assert r1[4]["final_obs"][i].tobytes() == r2[4]["final_obs"][i].tobytes()
            else:
                assert "_final_obs" not in r1[4]
        assert ended > n  # autoresets were exercised, both by the goal and by the time limit


def test_make_vec_vector_entry_point():
    env = gym.make_vec("ftql/MountainCar-v0", num_envs=5, vectorization_mode="vector_entry_point")
    assert isinstance(env.unwrapped, ftql.MountainCarVectorEnv)
    obs, _ = env.reset(seed=2)
    assert obs.shape == (5, 2)


def test_vector_reset_seeds_sub_env_i_with_seed_plus_i_for_many_seeds():
    n = 2000
    for base in [0, 10**6, 2**64 - 5]:
        obs, _ = ftql.MountainCarVectorEnv(n, mode="fast").reset(seed=base)
        want = np.array(
            [np.random.Generator(np.random.PCG64(np.random.SeedSequence(base + i))).uniform(-0.6, -0.4)
             for i in range(n)],
            dtype=np.float32,
        )
        assert obs[:, 0].tobytes() == want.tobytes()
        assert not obs[:, 1].any()


def test_fast_mode_stays_within_tolerance_of_exact():
    n = 256
    fast = ftql.MountainCarVectorEnv(n, mode="fast")
    exact = ftql.MountainCarVectorEnv(n, mode="exact")
    fast.reset(seed=5)
    exact.reset(seed=5)
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(150):
        a = rng.integers(0, 3, size=n)
        f, e = fast.step(a), exact.step(a)
        worst = max(worst, float(np.abs(f[0].astype(np.float64) - e[0].astype(np.float64)).max()))
        assert np.array_equal(f[2], e[2]) and np.array_equal(f[3], e[3])
    # The f64 states agree to ~1e-12 per step; the float32 observations to one f32 ulp at most.
    assert worst <= 1.2e-7, worst


@pytest.mark.parametrize(
    "kwargs, needle",
    [
        (dict(num_envs=0), "num_envs"),
        (dict(num_envs=4, mode="quick"), "mode"),
        (dict(num_envs=4, autoreset_mode="sometimes"), "autoreset_mode"),
        (dict(num_envs=4, max_episode_steps=0), "max_episode_steps"),
        (dict(num_envs=4, goal_velocity=float("nan")), "goal_velocity"),
    ],
)
def test_bad_vector_arguments_raise_value_error(kwargs, needle):
    with pytest.raises(ValueError, match=needle):
        ftql.MountainCarVectorEnv(**kwargs)


def test_bad_steps_and_seeds_raise_value_error():
    env = ftql.MountainCarVectorEnv(3)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions\[1\] = 3"):
        env.step(np.array([0, 3, 1]))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.array([0, 1]))
    with pytest.raises(ValueError, match="integers"):
        env.step(np.array([0.5, 1.0, 2.0]))
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=-1)
    single = ftql.MountainCarEnv()
    with pytest.raises(ValueError, match="seed"):
        single.reset(seed=-3)
    single.reset(seed=0)
    with pytest.raises(ValueError, match="valid action"):
        single.step(5)
    with pytest.raises(ValueError, match="render_mode"):
        ftql.MountainCarEnv(render_mode="ansi")


def test_copy_false_returns_the_envs_own_arrays_with_the_same_values():
    a_env = ftql.MountainCarVectorEnv(40, mode="fast", copy=False)
    b_env = ftql.MountainCarVectorEnv(40, mode="fast")
    a_env.reset(seed=9)
    b_env.reset(seed=9)
    rng = np.random.default_rng(2)
    first = None
    for _ in range(300):
        act = rng.integers(0, 3, size=40)
        a, b = a_env.step(act), b_env.step(act)
        if first is None:
            first = a[0]
        assert a[0] is first  # the same buffer every step, no allocation
        for x, y in zip(a[:4], b[:4]):
            assert np.array_equal(x, y)
