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
        cls(render_mode="human")
    env = cls()
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=-1)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="not a valid action"):
        env.step(7)
    with pytest.raises(gym.error.ResetNeeded):
        cls().step(0)


def test_step_classic_refuses_bad_states():
    with pytest.raises(ValueError, match="4 finite numbers"):
        ftql._core.step_classic("cartpole", [0.0, 0.0], 0)
    with pytest.raises(ValueError, match="unknown environment"):
        ftql._core.step_classic("pendulum", [0.0] * 4, 0)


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
