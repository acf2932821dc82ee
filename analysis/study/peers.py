"""The black-box peers of the loop: random search, GP Bayesian optimisation, Optuna's TPE and CMA-ES.

Each sees the full box scaled to the unit cube (an isotropic GP kernel and CMA-ES's single step size
need commensurate coordinates), and each proposal is one periodic verification run
(:class:`analysis.study.evaluator.PeriodicEvaluator`), as many as the budget affords.
"""

from __future__ import annotations

import importlib.util
from typing import Callable

import numpy as np

from analysis.study.evaluator import PeriodicEvaluator, to_box

__all__ = ["PEER_PACKAGES", "PEERS", "missing_packages", "run_random", "run_bo", "run_tpe", "run_cmaes"]

#: the import names each peer needs (the ``bench`` extra of pyproject.toml installs them)
PEER_PACKAGES = {"bo": ("bayes_opt",), "tpe": ("optuna",), "cmaes": ("optuna", "cmaes")}


def missing_packages(method: str) -> list[str]:
    """The import names ``method`` needs that are not installed (none for ``loop`` and ``random``)."""
    return [m for m in PEER_PACKAGES.get(method, ()) if importlib.util.find_spec(m) is None]


def run_random(ev: PeriodicEvaluator, seed: int) -> None:
    """Random search: uniform points in the full box until the budget is spent.

    Parameters
    ----------
    ev : PeriodicEvaluator
        Scores (and charges) each point; every peer runs as many evaluations as ``ev`` affords.
    seed : int
        Seeds ``numpy.random.default_rng([seed, 1])``.
    """
    rng = np.random.default_rng([int(seed), 1])
    while ev.affordable:
        ev(to_box(ev.bench, rng.uniform(size=len(ev.bench.box.names))))


def run_bo(ev: PeriodicEvaluator, seed: int) -> None:
    """GP Bayesian optimisation: ``bayes_opt.BayesianOptimization`` on the unit cube.

    Its default GP (scikit-learn, Matern 5/2) and acquisition (UCB), 5 random initial points, then one
    suggestion per evaluation; ``seed`` is its ``random_state``. See :func:`run_random` for ``ev``.
    """
    from bayes_opt import BayesianOptimization  # deferred: ~1.7 s, optional (docs/design.md, section 10)

    names = ev.bench.box.names
    n = ev.affordable
    opt = BayesianOptimization(f=lambda **u: ev(to_box(ev.bench, [u[k] for k in names])),
                               pbounds={k: (0.0, 1.0) for k in names}, random_state=int(seed), verbose=0,
                               allow_duplicate_points=True)
    opt.maximize(init_points=min(5, n), n_iter=max(n - 5, 0))


def _optuna(ev: PeriodicEvaluator, sampler) -> None:
    """One Optuna study maximising ``F`` on the unit cube with ``sampler``, as many trials as ``ev`` affords."""
    import optuna  # deferred: ~0.2 s, optional (docs/design.md, section 10)

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    names = ev.bench.box.names
    study = optuna.create_study(direction="maximize", sampler=sampler)
    study.optimize(lambda t: ev(to_box(ev.bench, [t.suggest_float(k, 0.0, 1.0) for k in names])),
                   n_trials=ev.affordable)


def run_tpe(ev: PeriodicEvaluator, seed: int) -> None:
    """Optuna's ``TPESampler(seed=seed)`` with its defaults (see :func:`run_random` for ``ev``)."""
    import optuna  # deferred: ~0.2 s, optional (docs/design.md, section 10)

    _optuna(ev, optuna.samplers.TPESampler(seed=int(seed)))


def run_cmaes(ev: PeriodicEvaluator, seed: int) -> None:
    """Optuna's ``CmaEsSampler(seed=seed)`` with its defaults (it needs the ``cmaes`` package; see
    :func:`run_random` for ``ev``)."""
    import optuna  # deferred: ~0.2 s, optional (docs/design.md, section 10)

    _optuna(ev, optuna.samplers.CmaEsSampler(seed=int(seed)))


PEERS: dict[str, Callable[[PeriodicEvaluator, int], None]] = {
    "random": run_random, "bo": run_bo, "tpe": run_tpe, "cmaes": run_cmaes}
