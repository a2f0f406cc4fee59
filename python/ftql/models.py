"""Trained deep learners you can keep: :class:`Model`, :func:`load`, and the export to
Stable-Baselines3."""

from __future__ import annotations

import functools
from typing import Optional

import gymnasium as gym
import numpy as np

from . import _core

def _as_obs_batch(obs, dim: int, states: Optional[int] = None) -> tuple[np.ndarray, bool]:
    """``obs`` as a C-contiguous ``(n, dim)`` float32 array, and whether it was one observation.
    A toy-text task's observations (``states`` of them) are state indices, as SB3 takes a
    ``Discrete`` space's: one int, or an ``(n,)`` array of them."""
    a = np.asarray(obs)
    if not (np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)):
        raise ValueError(f"observations must be numbers, got dtype {a.dtype}")
    if states is not None:
        if a.ndim > 1 or not np.array_equal(a, np.floor(a)) or ((a < 0) | (a >= states)).any():
            raise ValueError(f"observations must be state indices in 0..{states - 1} (an int or an (n,) array), "
                             f"got {obs!r}")
        single = a.ndim == 0
        return np.ascontiguousarray(a.reshape(-1, 1), dtype=np.float32), single
    single = a.ndim == 1
    if single:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != dim:
        raise ValueError(f"observations must have shape ({dim},) or (n, {dim}), got {np.asarray(obs).shape}")
    a = np.ascontiguousarray(a, dtype=np.float32)
    if not np.isfinite(a).all():
        raise ValueError("observations must be finite")
    return a, single


class Model:
    """A trained deep learner: its network, every option, the environment and the seed.

    Made by :func:`ftql.train` (``out["models"]``), read by :func:`ftql.load` from a file that
    ``ftql run --save-model`` or :meth:`save` wrote (safetensors, readable with
    ``safetensors.numpy.load_file`` and ``safetensors.torch.load_file``).

    - :meth:`predict` acts as Stable-Baselines3's ``predict(obs, deterministic=True)``: greedy
      actions, for one observation or a batch, returned with ``None`` as the state;
    - :meth:`q_values`: the network's Q values (C51: the means of its distributions);
    - :meth:`evaluate`: the greedy evaluation of ``ftql eval`` (the training run's own with the
      defaults);
    - :meth:`to_sb3_state_dict` / :meth:`to_sb3`: the same network as an SB3 ``DQN`` policy.
    """

    def __init__(self, core):
        if not isinstance(core, _core.Model):
            raise ValueError("ftql.Model wraps a trained model: use ftql.train(...)['models'] or ftql.load(path)")
        self._core = core

    def __repr__(self) -> str:
        return repr(self._core)

    env = property(lambda self: self._core.env, doc="The environment's ftql name (``cartpole``).")
    gym_id = property(lambda self: self._core.gym_id, doc="The Gymnasium id (``CartPole-v1``).")
    algo = property(lambda self: self._core.algo, doc="The learner (``dqn``, ``rainbow``, ...).")
    seed = property(lambda self: self._core.seed, doc="The training seed.")
    architecture = property(lambda self: self._core.architecture, doc="``4-256-256-2`` and parts.")
    metadata = property(lambda self: self._core.metadata, doc="The file's metadata (strings).")
    train_eval = property(lambda self: self._core.train_eval,
                          doc="The training run's final evaluation (a dict), or None.")

    @property
    def config(self) -> dict:
        """Every option of the training run (the file's ``config``)."""
        import json
        return json.loads(self._core.config)

    @property
    def observation_dim(self) -> int:
        """Values per observation: 1 on a toy-text task (the state index, which the network
        takes as its one-hot vector, as SB3 does)."""
        return self._core.obs_dim

    @functools.cached_property
    def _states(self) -> Optional[int]:
        """A toy-text task's state count; ``None`` for the tasks observed as vectors (read once:
        ``predict`` runs every step)."""
        space = gym.make(self.gym_id).observation_space
        return int(space.n) if isinstance(space, gym.spaces.Discrete) else None

    @property
    def n_actions(self) -> int:
        return self._core.n_actions

    def q_values(self, observation) -> np.ndarray:
        """Q values, float32: ``(n_actions,)`` for one observation, ``(n, n_actions)`` for a batch."""
        a, single = _as_obs_batch(observation, self.observation_dim, self._states)
        q = self._core.q_values(a)
        return q[0] if single else q

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        """Greedy actions as SB3's ``predict(..., deterministic=True)``: ``(actions, None)``, the
        actions an int64 array of shape ``()`` for one observation or ``(n,)`` for a batch."""
        if not deterministic:
            raise ValueError("ftql models act greedily (deterministic=True); exploration is training's")
        a, single = _as_obs_batch(observation, self.observation_dim, self._states)
        actions = self._core.predict(a)
        return (actions[0] if single else actions), None

    def evaluate(self, episodes: Optional[int] = None, robustness: Optional[bool] = None,
                 seed: Optional[int] = None, shift: Optional[dict] = None) -> dict:
        """The greedy evaluation of ``ftql eval``: ``episodes`` (default the training run's)
        from the evaluation stream of ``seed`` (default the training seed), in the task with
        ``shift`` applied (``{"force_mag": 8.0}``, the names of ``ftql run --shift``), with the
        robustness suite if ``robustness``. With the defaults it is the training run's final
        evaluation exactly."""
        if seed is not None and (not isinstance(seed, (int, np.integer)) or seed < 0):
            raise ValueError(f"seed must be a non-negative int, got {seed!r}")
        if episodes is not None and (not isinstance(episodes, (int, np.integer)) or not 1 <= episodes <= 1_000_000):
            raise ValueError(f"episodes must be an int in 1..=1000000, got {episodes!r}")
        if shift is not None and not isinstance(shift, dict):
            raise ValueError(f"shift must be a dict of parameter names to values, got {shift!r}")
        return self._core.evaluate(episodes, robustness, seed, shift)

    def tensors(self) -> dict:
        """The named tensors as the file holds them (PyTorch's ``[out, in]`` weights): ``trunk.{i}``,
        then ``head`` or (dueling) ``value`` and ``advantage``, each ``.weight`` and ``.bias``."""
        return self._core.tensors()

    def save(self, path) -> None:
        """Write the model as a safetensors file (atomically); :func:`ftql.load` reads it."""
        self._core.save(str(path))

    def sb3_policy_kwargs(self) -> dict:
        """The ``policy_kwargs`` of an SB3 ``DQN("MlpPolicy", ...)`` whose network this model fills."""
        return {"net_arch": list(self.config["net"])}

    def to_sb3_state_dict(self) -> dict:
        """This network as the ``state_dict`` of an SB3 ``DQN`` policy (numpy float32 arrays, keys
        ``q_net.q_net.{2i}.weight`` / ``.bias`` and the same under ``q_net_target``), so that
        ``sb3_model.policy.load_state_dict({k: torch.as_tensor(v) for k, v in d.items()})``
        makes SB3 act as ftql's network. The mapping (docs/guide/python.md, "Train, keep, and run in Stable-Baselines3"):

        - hidden layer ``i`` -> ``q_net.q_net.{2i}`` (SB3's ``nn.Sequential`` puts a ReLU between);
          the head -> ``q_net.q_net.{2n}``;
        - a dueling head ``Q = V + A - mean(A)`` is linear in the last hidden layer, so it folds
          into one layer: ``W = w_v + W_a - mean_a W_a``, ``b = b_v + b_a - mean(b_a)`` (in
          float64, then float32);
        - ``obs_scale="unit"`` folds into the first layer; noisy nets give their mean weights
          (what ftql evaluates);
        - C51 (``rainbow``) has no SB3 ``DQN`` counterpart and raises ``ValueError``.

        PyTorch sums in another order than ftql's kernel, so Q values agree to float32 rounding
        and greedy actions agree except where two actions' values are within it.
        """
        cfg = self.config
        if cfg.get("c51"):
            raise ValueError("a C51 model (distributional head, e.g. rainbow) has no SB3 DQN counterpart: "
                             "SB3's DQN outputs one value per action")
        t = self.tensors()
        hidden = len(cfg["net"])
        layers = [(t[f"trunk.{i}.weight"].astype(np.float64), t[f"trunk.{i}.bias"].astype(np.float64))
                  for i in range(hidden)]
        if cfg.get("dueling"):
            wv, bv = t["value.weight"].astype(np.float64), t["value.bias"].astype(np.float64)
            wa, ba = t["advantage.weight"].astype(np.float64), t["advantage.bias"].astype(np.float64)
            head = (wv + wa - wa.mean(axis=0, keepdims=True), bv + ba - ba.mean())
        else:
            head = (t["head.weight"].astype(np.float64), t["head.bias"].astype(np.float64))
        layers.append(head)
        box = self._core.obs_box
        if box is not None:
            lo, hi = (np.asarray(v, dtype=np.float64) for v in box)
            scale = 2.0 / (hi - lo)
            shift = -lo * scale - 1.0
            w0, b0 = layers[0]
            layers[0] = (w0 * scale[None, :], b0 + w0 @ shift)
        d = {}
        for prefix in ("q_net", "q_net_target"):
            for i, (w, b) in enumerate(layers):
                d[f"{prefix}.q_net.{2 * i}.weight"] = w.astype(np.float32)
                d[f"{prefix}.q_net.{2 * i}.bias"] = b.astype(np.float32)
        return d

    def to_sb3(self, env=None, **dqn_kwargs):
        """An SB3 ``DQN`` whose online and target networks are this model's (needs
        stable-baselines3 and torch): ``env`` defaults to ``gymnasium.make(self.gym_id)``. Its
        ``predict(obs, deterministic=True)`` takes ftql's greedy actions."""
        try:
            import torch
            from stable_baselines3 import DQN
        except ImportError as e:
            raise ImportError("Model.to_sb3 needs stable-baselines3 and torch (pip install stable-baselines3)") from e
        if env is None:
            env = gym.make(self.gym_id)
        kwargs = dict(policy_kwargs=self.sb3_policy_kwargs(), device="cpu")
        kwargs.update(dqn_kwargs)
        model = DQN("MlpPolicy", env, **kwargs)
        sd = {k: torch.as_tensor(v) for k, v in self.to_sb3_state_dict().items()}
        model.policy.load_state_dict(sd)
        return model


def load(path, env: Optional[str] = None) -> Model:
    """Read a model file (``ftql run --save-model``, :meth:`Model.save`). With ``env`` (``"cartpole"``
    or ``"CartPole-v1"``), a model of another environment is refused. A file that is truncated,
    not safetensors, not ftql's or of another architecture raises ``ValueError``."""
    m = Model(_core.load_model(str(path)))
    if env is not None and env not in (m.env, m.gym_id, f"ftql/{m.gym_id}"):
        raise ValueError(f"{path}: the model was trained on {m.gym_id}, not {env}")
    return m
