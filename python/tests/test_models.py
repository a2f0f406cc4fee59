"""Deep learners from Python, trained models saved and loaded, and the SB3 mapping.

The SB3 checks run twice: against a numpy forward pass written as SB3's ``QNetwork`` computes it
(``nn.Sequential`` of Linear and ReLU), always; and against SB3 and PyTorch themselves where they
are installed (a developer's venv; CI's has neither, torch being a multi-gigabyte install:
``scripts/sb3_export_check.py`` runs the same check and its output is quoted in
``results/models/README.md``).
"""

import csv
import json
import math
import os
import pathlib
import subprocess

import numpy as np
import pytest

import ftql

ROOT = pathlib.Path(__file__).resolve().parents[2]
TINY = dict(total_steps=1500, learning_starts=200, net=[16, 16], eval_episodes=4)


def _ftql_binary():
    exe = os.environ.get("FTQL_BIN", str(ROOT / "target" / "release" / "ftql"))
    if not pathlib.Path(exe).exists():
        subprocess.run(["cargo", "build", "--release", "--locked", "--bin", "ftql"], cwd=ROOT, check=True)
    return exe


@pytest.fixture(scope="module")
def trained():
    out = ftql.train("dueling-dqn", [3], env="acrobot", **TINY)
    return out["models"][0]


def _observations(env_id: str, n: int, seed: int = 0) -> np.ndarray:
    """``n`` observations a policy meets: states along random-action episodes of the env."""
    import gymnasium as gym
    env = gym.make(env_id)
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    rows = []
    while len(rows) < n:
        rows.append(obs)
        obs, _, term, trunc, _ = env.step(int(rng.integers(env.action_space.n)))
        if term or trunc:
            obs, _ = env.reset()
    return np.array(rows, dtype=np.float32)


def _sb3_forward(state_dict: dict, obs: np.ndarray) -> np.ndarray:
    """SB3's ``QNetwork.forward`` for an MlpPolicy: Linear, ReLU, ..., Linear, on float32."""
    x = obs.astype(np.float32)
    i = 0
    while f"q_net.q_net.{i}.weight" in state_dict:
        w, b = state_dict[f"q_net.q_net.{i}.weight"], state_dict[f"q_net.q_net.{i}.bias"]
        x = x @ w.T + b
        if f"q_net.q_net.{i + 2}.weight" in state_dict:
            x = np.maximum(x, 0)
        i += 2
    return x


def test_deep_train_rows_equal_the_cli_rows(tmp_path):
    out = tmp_path / "rows.csv"
    subprocess.run(
        [_ftql_binary(), "run", "--algo", "dqn", "--env", "cartpole", "--total-steps", "1500",
         "--learning-starts", "200", "--net", "16,16", "--eval-episodes", "4", "--robustness",
         "--seeds", "3", "--seed", "5", "--out", str(out)],
        check=True, capture_output=True,
    )
    rows = list(csv.DictReader(open(out)))
    got = ftql.train("dqn", range(5, 8), env="cartpole", robustness=True, threads=1, **TINY)
    num = lambda s: math.nan if s == "" else float(s)
    assert list(got["seed"]) == [int(r["seed"]) for r in rows]
    for col in ["first_success_episode", "steps_to_first_success", "total_steps", "episodes",
                "gradient_steps", "eval_mean_return", "eval_success_rate", "ft_corrections",
                "eval_success_action_noise", "eval_success_force_mag", "eval_success_gravity",
                "eval_success_wide_start"]:
        np.testing.assert_array_equal(got[col], [num(r[col]) for r in rows], err_msg=col)
    ep = got["episode_rows"]
    assert ep["seed"].shape == ep["return"].shape == ep["steps"].shape
    for k, s in enumerate(range(5, 8)):
        assert (ep["seed"] == s).sum() == got["episodes"][k]
        assert ep["steps"][ep["seed"] == s].sum() <= got["total_steps"][k]
    # CartPole's return is its step count, up to the episode cut by the step budget.
    np.testing.assert_array_equal(ep["return"], ep["steps"].astype(float))
    assert [m.seed for m in got["models"]] == [5, 6, 7]


def test_save_load_predict_round_trip(trained, tmp_path):
    p = tmp_path / "m.safetensors"
    trained.save(p)
    back = ftql.load(p)
    assert back.metadata == trained.metadata
    obs = _observations("Acrobot-v1", 1000)
    np.testing.assert_array_equal(back.q_values(obs), trained.q_values(obs))
    actions, state = back.predict(obs)
    assert state is None and actions.dtype == np.int64 and actions.shape == (1000,)
    np.testing.assert_array_equal(actions, trained.q_values(obs).argmax(axis=1))
    one, _ = back.predict(obs[7])
    assert one.shape == () and one == actions[7]
    np.testing.assert_array_equal(back.q_values(obs[7]), back.q_values(obs)[7])
    # The file reproduces the training run's final evaluation exactly.
    assert back.evaluate() == trained.train_eval
    assert back.config["env"] == "acrobot" and back.config["dueling"] is True


def test_files_open_with_safetensors_numpy(trained, tmp_path):
    st = pytest.importorskip("safetensors.numpy")
    from safetensors import safe_open
    p = tmp_path / "m.safetensors"
    trained.save(p)
    t = st.load_file(str(p))
    assert sorted(t) == sorted(trained.tensors())
    assert t["trunk.0.weight"].shape == (16, 6) and t["trunk.0.weight"].dtype == np.float32
    assert t["advantage.weight"].shape == (3, 16) and t["value.weight"].shape == (1, 16)
    with safe_open(str(p), framework="numpy") as f:
        meta = f.metadata()
    assert meta["format"] == "ftql-model" and meta["gym_id"] == "Acrobot-v1"
    assert json.loads(meta["config"])["net"] == [16, 16]
    # A forward pass from the file's tensors alone, as a user would write it.
    obs = _observations("Acrobot-v1", 200, seed=1)
    h = np.maximum(obs @ t["trunk.0.weight"].T + t["trunk.0.bias"], 0)
    h = np.maximum(h @ t["trunk.1.weight"].T + t["trunk.1.bias"], 0)
    adv = h @ t["advantage.weight"].T + t["advantage.bias"]
    q = h @ t["value.weight"].T + t["value.bias"] + adv - adv.mean(axis=1, keepdims=True)
    np.testing.assert_allclose(q, trained.q_values(obs), rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("algo, env", [("dqn", "cartpole"), ("dueling-dqn", "acrobot"), ("dqn", "mountaincar")])
def test_sb3_state_dict_takes_ftql_actions(algo, env):
    m = ftql.train(algo, [1], env=env, **TINY)["models"][0]
    sd = m.to_sb3_state_dict()
    n = len(TINY["net"])
    assert sorted(sd) == sorted(f"{p}.q_net.{2 * i}.{w}" for p in ("q_net", "q_net_target")
                                for i in range(n + 1) for w in ("weight", "bias"))
    obs = _observations(m.gym_id, 1000, seed=2)
    q_sb3 = _sb3_forward(sd, obs)
    np.testing.assert_allclose(q_sb3, m.q_values(obs), rtol=1e-5, atol=1e-5)
    np.testing.assert_array_equal(q_sb3.argmax(axis=1), m.predict(obs)[0])


@pytest.mark.parametrize("algo, env, states", [("dqn", "frozenlake", 16), ("dueling-dqn", "taxi", 500)])
def test_toy_text_models_take_state_indices_as_sb3_does(algo, env, states):
    # SB3's preprocess_obs makes a Discrete observation its one-hot vector before the MlpPolicy.
    m = ftql.train(algo, [2], env=env, **TINY)["models"][0]
    assert m.observation_dim == 1
    sd = m.to_sb3_state_dict()
    assert sd["q_net.q_net.0.weight"].shape == (TINY["net"][0], states)
    s = np.arange(states)
    q_sb3 = _sb3_forward(sd, np.eye(states, dtype=np.float32)[s])
    np.testing.assert_allclose(q_sb3, m.q_values(s), rtol=1e-5, atol=1e-5)
    np.testing.assert_array_equal(q_sb3.argmax(axis=1), m.predict(s)[0])
    a, _ = m.predict(3)
    assert a.shape == () and a == q_sb3[3].argmax()
    for bad in [states, -1, 1.5, [[0]]]:
        with pytest.raises(ValueError, match="state indices"):
            m.predict(bad)


def test_sb3_itself_acts_as_ftql(trained):
    pytest.importorskip("stable_baselines3")
    torch = pytest.importorskip("torch")
    from safetensors.torch import load_file
    sb3 = trained.to_sb3()
    obs = _observations("Acrobot-v1", 1000, seed=3)
    actions, _ = sb3.predict(obs, deterministic=True)
    np.testing.assert_array_equal(actions, trained.predict(obs)[0])
    with torch.no_grad():
        q = sb3.q_net(torch.as_tensor(obs)).numpy()
    np.testing.assert_allclose(q, trained.q_values(obs), rtol=1e-5, atol=1e-5)


def test_rainbow_models_predict_but_do_not_map_to_sb3():
    m = ftql.train("rainbow", [0], env="cartpole", total_steps=800, learning_starts=100, net=[8],
                   eval_episodes=1)["models"][0]
    q = m.q_values(np.zeros(4, dtype=np.float32))
    assert q.shape == (2,)
    with pytest.raises(ValueError, match="C51"):
        m.to_sb3_state_dict()


def test_bad_model_files_raise_value_error(trained, tmp_path):
    good = tmp_path / "good.safetensors"
    trained.save(good)
    data = good.read_bytes()
    cut = tmp_path / "cut.safetensors"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="not a safetensors file"):
        ftql.load(cut)
    junk = tmp_path / "junk.safetensors"
    junk.write_text("hello, not a model")
    with pytest.raises(ValueError, match="not a safetensors file"):
        ftql.load(junk)
    with pytest.raises(ValueError, match="trained on Acrobot-v1, not cartpole"):
        ftql.load(good, env="cartpole")
    with pytest.raises(ValueError, match="cannot read"):
        ftql.load(tmp_path / "missing.safetensors")
    st = pytest.importorskip("safetensors.numpy")
    from safetensors import safe_open
    with safe_open(str(good), framework="numpy") as f:
        meta = f.metadata()
    tensors = st.load_file(str(good))
    plain = tmp_path / "plain.safetensors"
    st.save_file(tensors, str(plain))
    with pytest.raises(ValueError, match="not an ftql model"):
        ftql.load(plain)
    cfg = json.loads(meta["config"])
    cfg["net"] = [32, 16]
    other = tmp_path / "other.safetensors"
    st.save_file(tensors, str(other), metadata=dict(meta, config=json.dumps(cfg)))
    with pytest.raises(ValueError, match=r"trunk.0.weight has shape \[16, 6\], the network needs \[32, 6\]"):
        ftql.load(other)
    cfg = json.loads(meta["config"])
    cfg["env"] = "cartpole"
    moved = tmp_path / "moved.safetensors"
    st.save_file(tensors, str(moved), metadata=dict(meta, config=json.dumps(cfg), env="cartpole"))
    with pytest.raises(ValueError, match=r"shape \[16, 6\], the network needs \[16, 4\]"):
        ftql.load(moved)


def test_bad_arguments_raise_value_error(trained):
    with pytest.raises(ValueError, match=r"shape \(6,\) or \(n, 6\)"):
        trained.predict(np.zeros(4))
    with pytest.raises(ValueError, match="deterministic"):
        trained.predict(np.zeros(6), deterministic=False)
    with pytest.raises(ValueError, match="finite"):
        trained.q_values(np.full(6, np.nan))
    with pytest.raises(ValueError, match="episodes"):
        trained.evaluate(episodes=0)
    with pytest.raises(ValueError, match="force_mag is not a parameter of --env acrobot|force_mag"):
        trained.evaluate(shift={"force_mag": 8.0})
    with pytest.raises(ValueError, match="bogus"):
        trained.evaluate(shift={"bogus": 1.0})
    with pytest.raises(ValueError, match="net"):
        ftql.train("dqn", [0], env="cartpole", net=[0])


def test_evaluate_under_a_shift_changes_the_task(trained):
    # The tiny model never swings up in 500 steps: a 50-step limit caps every return at -50.
    base = trained.evaluate(episodes=20)
    short = trained.evaluate(episodes=20, shift={"max_steps": 50})
    assert base == {"episodes": 20, "mean_return": -500.0, "success_rate": 0.0}
    assert short == {"episodes": 20, "mean_return": -50.0, "success_rate": 0.0}
    robust = trained.evaluate(episodes=5, robustness=True)
    assert set(robust) >= {"eval_success_action_noise", "eval_success_link_mass_2"}


def test_tabular_q_tables_are_the_cli_tables(tmp_path):
    got = ftql.train("ql", [2], env="cartpole", grid="6x6x8x8", episodes=200)
    q = got["q_tables"][0]
    assert q.shape == (6, 6, 8, 8, 2) and q.dtype == np.float64
    saved = tmp_path / "cli.npy"
    subprocess.run([_ftql_binary(), "run", "--env", "cartpole", "--grid", "6x6x8x8", "--episodes", "200",
                    "--seed", "2", "--save-q", str(saved)], check=True, capture_output=True)
    np.testing.assert_array_equal(np.load(saved), q)
    mine = tmp_path / "py.npy"
    np.save(mine, q)
    ev = subprocess.run([_ftql_binary(), "eval", "--q-file", str(mine), "--env", "cartpole", "--grid", "6x6x8x8",
                         "--episodes", "10"], check=True, capture_output=True, text=True).stdout
    assert "greedy evaluation (10 episodes)" in ev
    assert "q_tables" not in ftql.train("ql", [2], env="cartpole", grid="6x6x8x8", episodes=20, models=False)
