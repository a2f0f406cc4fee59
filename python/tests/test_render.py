"""Gymnasium's render modes on every ftql env of the registry: the same frames as Gymnasium's own
env of the same id over an episode (an RGB array pixel for pixel, an ANSI string character for
character), ``"human"`` drawing without error (SDL's dummy video driver), ``RecordVideo`` writing
a file, a copy drawing as the original, and a mode the env lacks refused. The RGB and human
tests are skipped where pygame is missing (``pip install "ftql[render]"``)."""

import copy
import importlib.util
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.envs.registration import load_env_creator

import ftql

NAMES = ftql._core.env_names()
INFO = {n: ftql._core.env_info(n) for n in NAMES}
HAVE_PYGAME = importlib.util.find_spec("pygame") is not None
needs_pygame = pytest.mark.skipif(not HAVE_PYGAME, reason="pygame is not installed")


def _same(a, b) -> bool:
    return a == b if isinstance(a, str) else np.array_equal(a, b)


def _episode_frames(gym_id: str, mode: str, seed: int, steps: int):
    """Pairs of frames, Gymnasium's env and ftql's, over an episode of random actions."""
    theirs, ours = gym.make(gym_id, render_mode=mode), gym.make("ftql/" + gym_id, render_mode=mode)
    rng = np.random.default_rng(seed)
    theirs.reset(seed=seed), ours.reset(seed=seed)
    yield theirs.render(), ours.render()
    for _ in range(steps):
        action = int(rng.integers(theirs.action_space.n))
        out = theirs.step(action)
        assert ours.step(action)[1:4] == out[1:4]
        yield theirs.render(), ours.render()
        if out[2] or out[3]:
            break
    theirs.close(), ours.close()


@pytest.mark.parametrize("name", NAMES)
def test_the_modes_are_gymnasiums(name):
    gym_id = INFO[name]["gym_id"]
    ours = gym.make("ftql/" + gym_id).metadata
    theirs = gym.make(gym_id).metadata
    assert sorted(ours["render_modes"]) == sorted(theirs["render_modes"])
    assert ours["render_fps"] == theirs["render_fps"]


@pytest.mark.parametrize("name", [n for n in NAMES if INFO[n]["toy_text"]])
def test_ansi_frames_are_gymnasiums(name):
    pairs = list(_episode_frames(INFO[name]["gym_id"], "ansi", seed=1, steps=60))
    assert len(pairs) > 1 and all(isinstance(o, str) and o == t for t, o in pairs)


@needs_pygame
@pytest.mark.parametrize("name", NAMES)
def test_rgb_frames_are_gymnasiums_pixel_for_pixel(name):
    pairs = list(_episode_frames(INFO[name]["gym_id"], "rgb_array", seed=2, steps=40))
    assert len(pairs) > 1
    for i, (theirs, ours) in enumerate(pairs):
        assert ours.dtype == np.uint8 and ours.ndim == 3 and ours.shape[2] == 3
        assert np.array_equal(theirs, ours), f"frame {i} differs"
    # The frames move: a test of copies of one picture would pass on a frozen renderer.
    assert any(not np.array_equal(pairs[0][1], o) for _, o in pairs[1:])


@needs_pygame
@pytest.mark.parametrize("name", NAMES)
def test_human_mode_draws_at_each_step(name, monkeypatch):
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    env = gym.make("ftql/" + INFO[name]["gym_id"], render_mode="human")
    env.reset(seed=0)
    for a in [0, 1, 0]:
        env.step(a)
    assert env.render() is None
    env.close()


@needs_pygame
@pytest.mark.filterwarnings("ignore:.*Overwriting existing videos")
def test_record_video_writes_a_file(tmp_path):
    pytest.importorskip("moviepy")
    env = gym.wrappers.RecordVideo(gym.make("ftql/CartPole-v1", render_mode="rgb_array"),
                                   str(tmp_path), episode_trigger=lambda e: True, disable_logger=True)
    env.reset(seed=0)
    done = False
    while not done:
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        done = terminated or truncated
    env.close()
    videos = list(tmp_path.glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000


@pytest.mark.parametrize("name", NAMES)
def test_a_copy_draws_and_steps_as_the_original(name):
    mode = "rgb_array" if HAVE_PYGAME else ("ansi" if INFO[name]["toy_text"] else None)
    if mode is None:
        pytest.skip("pygame is not installed")
    env = gym.make("ftql/" + INFO[name]["gym_id"], render_mode=mode).unwrapped
    rng = np.random.default_rng(3)
    env.reset(seed=3)
    for _ in range(5):
        env.step(int(rng.integers(env.action_space.n)))
    env.render()
    copies = [copy.deepcopy(env), pickle.loads(pickle.dumps(env))]
    for _ in range(30):
        a = int(rng.integers(env.action_space.n))
        out, frame = env.step(a), env.render()
        for other in copies:
            got = other.step(a)
            np.testing.assert_array_equal(got[0], out[0])
            assert got[1:4] == out[1:4]
            assert _same(other.render(), frame)
        if out[2]:
            break


@pytest.mark.parametrize("name", NAMES)
def test_a_mode_the_env_lacks_is_refused(name):
    make = load_env_creator(gym.spec("ftql/" + INFO[name]["gym_id"]).entry_point)
    with pytest.raises(ValueError, match=r"render_mode='rgb'.*allowed are 'human', .*'rgb_array', None"):
        make(render_mode="rgb")
    if not INFO[name]["toy_text"]:
        with pytest.raises(ValueError, match=r"render_mode='ansi'"):
            make(render_mode="ansi")
    # Gymnasium's make-level mode, as for Gymnasium's envs: a list of the rgb_array frames.
    env = gym.make("ftql/" + INFO[name]["gym_id"], render_mode="rgb_array_list")
    assert env.render_mode == "rgb_array_list"


def test_without_a_mode_render_warns_and_gives_nothing():
    env = gym.make("ftql/FrozenLake-v1")
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.unwrapped.render() is None
