"""Training and studies: every learner on every environment, as ``ftql run`` and ``ftql study``."""

from __future__ import annotations

from typing import Iterable, Optional

import numpy as np

from . import _core
from .models import Model

def train(algo: str = "ql", seeds: Iterable[int] = range(10), *, threads: Optional[int] = None,
          progress: bool = False, models: bool = True, **options):
    """Train one learner per seed, as ``ftql run --algo ALGO --seeds`` does: every learner, every
    environment (``env="cartpole"``, ``"acrobot"``, default ``"mountaincar"``).

    Options take the study-file names (``alpha``, ``epsilon``, ``k``, ``r_star``, ``action_noise``,
    ``preset``, ``net``, ``total_steps``, ...) and the CLI's validation: a bad name or value raises
    ``ValueError`` naming it. Returns a dict:

    - the per-seed rows, one numpy array per column of ``ftql run --seeds --out`` (``seed``,
      ``first_success_episode``, ``a``, ``b``, ``c`` as a fraction, ``steps_to_first_success``,
      ``total_steps``, ``ft_corrections``, ...; the deep learners add ``episodes``,
      ``gradient_steps``, ``eval_mean_return``, ``eval_success_rate`` and, with
      ``robustness=True``, the suite's columns; NaN = never), also as a pandas DataFrame under
      ``"frame"`` when pandas is installed;
    - the per-episode rows: ``returns`` of shape ``(len(seeds), episodes)`` for the tabular
      learners (the batch engine, many seeds cheaply); ``episode_rows`` (long form: ``seed``,
      ``episode``, ``return``, ``steps``, ``epsilon``, ``success``, ``ft_fired``; a DataFrame as
      ``"episode_frame"`` with pandas) for the deep learners;
    - the trained learners (``models=False`` keeps none, for many seeds): ``models``, each seed's
      network as an :class:`ftql.Model` (deep learners), or ``q_tables``, each seed's final Q
      table as a numpy array of the shape ``ftql run --save-q`` writes (tabular learners; ``ftql
      eval --q-file`` evaluates one saved with ``numpy.save``).

    The GIL is released while learners train; Ctrl-C interrupts between slices of seeds. With
    ``progress=True`` a bar is drawn on stderr.
    """
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("seeds must not be empty")
    if any(s < 0 for s in seeds):
        raise ValueError("seeds must be non-negative ints")
    opts = dict(options)
    opts["algo"] = algo
    out = _core.train(seeds, opts, threads, progress, bool(models))
    if "models" in out:
        out["models"] = [Model(m) for m in out["models"]]
    try:
        import pandas as pd
    except ImportError:
        return out
    skip = {"returns", "episode_rows", "models", "q_tables"}
    out["frame"] = pd.DataFrame({k: v for k, v in out.items() if k not in skip})
    if "episode_rows" in out:
        out["episode_frame"] = pd.DataFrame(out["episode_rows"])
    return out


def study(path, *, seeds: Optional[int] = None, threads: Optional[int] = None, progress: bool = False):
    """Run a study file (``studies/*.toml``) as ``ftql study`` does, without writing files.

    Returns ``rows`` (``variant``, ``seed``, ``first_success_episode``, ``a``, ``re_success``; NaN =
    never) and ``stats``, the report's tidy table (``variant, metric, statistic, value``), each as a
    dict of columns, or as pandas DataFrames when pandas is installed. A bad file raises
    ``ValueError`` naming the key; Ctrl-C interrupts between variants.
    """
    out = _core.study(str(path), seeds, threads, progress)
    stats = out.pop("stats")
    stats["value"] = np.array([float(v) if v != "" else np.nan for v in stats["value"]])
    rows = {k: (np.array(v) if k == "variant" else v) for k, v in out.items()}
    try:
        import pandas as pd
    except ImportError:
        return {"rows": rows, "stats": stats}
    return {"rows": pd.DataFrame(rows), "stats": pd.DataFrame(stats)}
