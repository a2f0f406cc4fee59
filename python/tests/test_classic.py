"""CartPole-v1 and Acrobot-v1 from Python: ``gymnasium.make("ftql/...")`` against Gymnasium's own
environments, observation, reward and both flags bit for bit over whole episodes (random actions
and seeded resets), and bad arguments refused with ValueError."""

import gymnasium as gym
import numpy as np
import pytest

import ftql  # noqa: F401  (registers ftql/CartPole-v1 and ftql/Acrobot-v1)


def policies(env_id, n):
    if env_id.startswith("CartPole"):
        # random, and one that balances to the 500-step limit (truncation)
        return ["random", lambda s: 1 if s[2] + 0.5 * s[3] > 0 else 0][:n]
    # random, and one that swings up (termination)
    return ["random", lambda s: 2 if s[3] > 0 else 0][:n]


@pytest.mark.parametrize("env_id", ["CartPole-v1", "Acrobot-v1"])
def test_bit_for_bit_against_gymnasium(env_id):
    ends = set()
    for policy in policies(env_id, 2):
        for seed in range(4):
            ref, ours = gym.make(env_id), gym.make("ftql/" + env_id)
            o1, _ = ref.reset(seed=seed)
            o2, _ = ours.reset(seed=seed)
            assert o1.dtype == o2.dtype == np.float32
            np.testing.assert_array_equal(o1, o2)
            pick = np.random.default_rng(seed)
            while True:
                if policy == "random":
                    a = int(pick.integers(ref.action_space.n))
                else:
                    a = policy(ref.unwrapped.state)
                r1 = ref.step(a)
                r2 = ours.step(a)
                np.testing.assert_array_equal(r1[0], r2[0])
                assert r1[1:4] == r2[1:4]
                np.testing.assert_array_equal(np.asarray(ref.unwrapped.state, dtype=np.float64),
                                              ours.unwrapped.state)
                if r1[2] or r1[3]:
                    ends.add("terminated" if r1[2] else "truncated")
                    break
    assert ends == {"terminated", "truncated"}


@pytest.mark.parametrize("cls", [ftql.CartPoleEnv, ftql.AcrobotEnv])
def test_bad_arguments_raise_value_error(cls):
    with pytest.raises(ValueError, match="render_mode"):
        cls(render_mode="ansi")
    env = cls()
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=-1)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="not a valid action"):
        env.step(7)
    with pytest.raises(gym.error.ResetNeeded):
        cls().step(0)


def test_the_core_step_refuses_bad_states():
    with pytest.raises(ValueError, match="4 finite numbers"):
        ftql._core.EnvCore("cartpole").step([0.0, 0.0], 0, np.random.default_rng(0).random)
    with pytest.raises(ValueError, match="unknown environment"):
        ftql._core.EnvCore("pendulum")


def test_train_on_every_environment():
    out = ftql.train("ftql", seeds=range(3), env="cartpole", episodes=40, k=10.0, r_star=500.0)
    assert out["returns"].shape == (3, 40)
    assert (out["returns"] >= 1).all() and (out["returns"] <= 500).all()
    out = ftql.train("ql", seeds=[5], env="acrobot", episodes=20)
    assert ((out["returns"] <= 0) & (out["returns"] >= -500)).all()
    with pytest.raises(ValueError, match="masscart"):
        ftql.train("ql", seeds=[0], env="acrobot", masscart=2.0)
    with pytest.raises(ValueError, match="env"):
        ftql.train("ql", seeds=[0], env="pendulum")


VECTOR = {"CartPole-v1": ftql.CartPoleVectorEnv, "Acrobot-v1": ftql.AcrobotVectorEnv}


@pytest.mark.parametrize("env_id", ["CartPole-v1", "Acrobot-v1"])
@pytest.mark.parametrize("mode", ["next_step", "same_step"])
def test_exact_vector_env_equals_sync_vector_env(env_id, mode):
    n, steps = 13, 700
    am = gym.vector.AutoresetMode.NEXT_STEP if mode == "next_step" else gym.vector.AutoresetMode.SAME_STEP
    ours = VECTOR[env_id](n, mode="exact", autoreset_mode=mode)
    theirs = gym.vector.SyncVectorEnv([lambda: gym.make(env_id) for _ in range(n)], autoreset_mode=am)
    assert ours.metadata["autoreset_mode"] == theirs.metadata["autoreset_mode"]
    assert ours.observation_space == theirs.observation_space
    assert ours.action_space == theirs.action_space
    rng = np.random.default_rng(7)
    na = ours.single_action_space.n
    for seed in [0, 123, 2**40]:
        o1, _ = ours.reset(seed=seed)
        o2, _ = theirs.reset(seed=seed)
        assert o1.tobytes() == o2.tobytes()
        ended, obs = 0, o1
        for _ in range(steps):
            a = rng.integers(0, na, size=n)
            if env_id.startswith("Acrobot"):  # mostly the swing-up policy, so episodes terminate
                a = np.where(rng.random(n) < 0.8, np.where(obs[:, 5] > 0, 2, 0), a)
            r1, r2 = ours.step(a), theirs.step(a)
            obs = r1[0]
            assert r1[0].tobytes() == r2[0].tobytes() and r1[0].dtype == np.float32
            assert np.array_equal(r1[1], r2[1]) and r1[1].dtype == r2[1].dtype
            assert np.array_equal(r1[2], r2[2]) and np.array_equal(r1[3], r2[3])
            ended += int((r1[2] | r1[3]).sum())
            if mode == "same_step":
                assert ("_final_obs" in r1[4]) == ("_final_obs" in r2[4])
                if "_final_obs" in r2[4]:
                    assert np.array_equal(r1[4]["_final_obs"], r2[4]["_final_obs"])
                    for i in np.flatnonzero(r2[4]["_final_obs"]):
                        assert r1[4]["final_obs"][i].tobytes() == r2[4]["final_obs"][i].tobytes()
        assert ended > 2 * n, f"autoresets exercised: {ended}"
    # The reset options of Gymnasium's reset box.
    o1, _ = ours.reset(seed=4, options={"low": -0.01, "high": 0.02})
    o2, _ = theirs.reset(seed=4, options={"low": -0.01, "high": 0.02})
    assert o1.tobytes() == o2.tobytes()


@pytest.mark.parametrize("env_id", ["CartPole-v1", "Acrobot-v1"])
def test_fast_vector_env_tracks_exact_and_make_vec(env_id):
    n = 37  # four lane blocks and a scalar tail
    exact = VECTOR[env_id](n, mode="exact")
    fast = gym.make_vec(f"ftql/{env_id}", num_envs=n, vectorization_mode="vector_entry_point", mode="fast")
    assert isinstance(fast.unwrapped, VECTOR[env_id]) and fast.unwrapped.mode == "fast"
    o1, _ = exact.reset(seed=9)
    o2, _ = fast.reset(seed=9)
    assert o1.tobytes() == o2.tobytes()
    rng = np.random.default_rng(1)
    for step in range(40):  # chaotic dynamics: the 1e-12 per step grows, but stays small early
        a = rng.integers(0, exact.single_action_space.n, size=n)
        r1, r2 = exact.step(a), fast.step(a)
        np.testing.assert_allclose(r1[0], r2[0], rtol=0, atol=1e-5)
        assert np.array_equal(r1[2], r2[2]) and np.array_equal(r1[1], r2[1])


@pytest.mark.parametrize("env_id", ["ftql/CartPole-v1", "ftql/Acrobot-v1", "ftql/MountainCar-v0"])
def test_check_env_passes_on_every_single_env(env_id):
    from gymnasium.utils.env_checker import check_env
    check_env(gym.make(env_id).unwrapped)


def test_bad_vector_arguments_raise_value_error_on_both():
    for cls in VECTOR.values():
        with pytest.raises(ValueError, match="num_envs"):
            cls(0)
        with pytest.raises(ValueError, match="mode"):
            cls(2, mode="quick")
        env = cls(2)
        env.reset(seed=0)
        with pytest.raises(ValueError, match="not a valid action"):
            env.step(np.array([0, 5]))
        with pytest.raises(ValueError, match="shape"):
            env.step(np.array([0]))
        with pytest.raises(ValueError, match="seed"):
            env.reset(seed=-1)
