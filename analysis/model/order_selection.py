"""Choose the actuator's input order per iteration by cross-validation over whole simulations.

The crawler's actuator needs input terms of order 2 to 4 (:mod:`analysis.model.input_terms`,
docs/model.md "The actuator model on the crawler"), and which order holds depends on the
box: on the crawler main job's full box (iteration 0) order 4 with the input rate gives
held-out Gammas 0.762 / 0.542 (``r_dot`` / chained ``xi``) and order 2 only 0.635 / 0.479,
while on the first shrunk box order 4 falls to 0.478 / 0.421 and order 2 holds
(0.639 / 0.493). :class:`InputOrderSearch` therefore tries every candidate order on the
iteration's own training simulations and refits the chosen one on all of them.

Folds are groups of whole training simulations (``np.array_split`` of the simulations in
their given order, so the split is deterministic): a simulation's cycles share its
initial transient and its shape history, so splitting one across folds would leak. Each
candidate is fitted on the other folds and scored on the held-out fold with the one-step
Gammas of :func:`analysis.model.metrics.one_step_gammas`. The score of an order is the smaller
of its two fold-mean Gammas, ``min(mean Gamma r_dot, mean Gamma xi)``: the acceptance
needs both held-out Gammas to pass a threshold, and on the crawler the chained ``xi`` is
the binding one (it is bounded by the locomotion model's Gamma). The highest score wins;
ties (within :data:`TIE_TOLERANCE`) go to the lower order, the simpler model.
"""

from __future__ import annotations

import logging
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np
from sklearn.base import BaseEstimator, clone

from analysis.features.extract import Features
from analysis.model.chained import ChainedModel
from analysis.model.data import PhaseSamples
from analysis.model.input_terms import check_candidate_orders
from analysis.model.metrics import one_step_gammas

__all__ = ["InputOrderSearch", "OrderScore", "TIE_TOLERANCE", "check_candidate_orders", "choose_order",
           "simulation_folds"]

log = logging.getLogger(__name__)

TIE_TOLERANCE = 1e-9
"""Scores closer than this are a tie, resolved towards the lower order."""


def simulation_folds(n_simulations: int, folds: int) -> list[np.ndarray]:
    """Indices of the simulations held out in each fold: ``np.array_split(arange(n), folds)``.

    Raises
    ------
    ValueError
        If ``folds`` is not an integer in ``[2, n_simulations]``.
    """
    if isinstance(folds, bool) or int(folds) != folds or not 2 <= folds <= n_simulations:
        raise ValueError(f"input-order cross-validation folds must be an integer in [2, {n_simulations}] "
                         f"(the training simulations), got {folds!r}")
    return np.array_split(np.arange(n_simulations), int(folds))


@dataclass(frozen=True)
class OrderScore:
    """Cross-validated Gammas of one candidate input order.

    Attributes
    ----------
    order : int
    gamma_r_dot, gamma_xi : ndarray, shape (folds,)
        One-step Gamma of the shape velocity and chained Gamma of the body velocity on each held-out fold.
    """

    order: int
    gamma_r_dot: np.ndarray
    gamma_xi: np.ndarray

    @property
    def score(self) -> float:
        """The selection score: ``min(mean gamma_r_dot, mean gamma_xi)``."""
        return float(min(self.gamma_r_dot.mean(), self.gamma_xi.mean()))

    def to_mapping(self) -> dict:
        """A JSON-ready row: the order, the fold means and standard deviations, the score, the per-fold values."""
        return {"order": self.order, "cv_gamma_r_dot": float(self.gamma_r_dot.mean()),
                "cv_gamma_xi": float(self.gamma_xi.mean()), "cv_gamma_r_dot_std": float(self.gamma_r_dot.std()),
                "cv_gamma_xi_std": float(self.gamma_xi.std()), "score": self.score,
                "fold_gamma_r_dot": self.gamma_r_dot.tolist(), "fold_gamma_xi": self.gamma_xi.tolist()}


def choose_order(scores) -> OrderScore:
    """The winning candidate: the highest :attr:`OrderScore.score`, ties (within ``TIE_TOLERANCE``) to the lower order.

    Raises
    ------
    ValueError
        If ``scores`` is empty.
    """
    scores = list(scores)
    if not scores:
        raise ValueError("no candidate orders were scored")
    best = scores[0]
    for s in scores[1:]:
        if s.score > best.score + TIE_TOLERANCE or (abs(s.score - best.score) <= TIE_TOLERANCE
                                                    and s.order < best.order):
            best = s
    return best


_POOL_FEATURES: list | None = None  # the training simulations, in each worker process of a parallel search


def _hold_features(features: list) -> None:
    global _POOL_FEATURES
    _POOL_FEATURES = features


def _fold_gammas(model: ChainedModel, held: np.ndarray, features: list | None = None) -> tuple[float, float]:
    """Fit ``model`` without the simulations ``held`` and return its one-step Gammas on them."""
    features = _POOL_FEATURES if features is None else features
    held_set = set(held.tolist())
    fitted = model.fit(PhaseSamples.from_features([f for i, f in enumerate(features) if i not in held_set]))
    g = one_step_gammas(fitted, PhaseSamples.from_features([features[i] for i in held]))
    return g["gamma_r_dot"], g["gamma_xi"]


class InputOrderSearch(BaseEstimator):
    """Pick the actuator's ``input_order`` among ``orders`` by cross-validation over simulations.

    Parameters
    ----------
    model : ChainedModel
        The template; only its actuator's ``input_order`` is varied (``actuator__input_order``).
    orders : sequence of int
        Candidate orders, at least 2, distinct, each in ``[1, MAX_INPUT_ORDER]``.
    folds : int
        Folds of whole training simulations, in ``[2, number of simulations]``.
    n_jobs : int
        Processes that fit the folds side by side; 1 fits them here, one after the other. A fold fitted
        in a worker can differ from one fitted here in the last bits (see ``analysis.optimise.slsqp.optimise_cycle``).

    Learned attributes
    ------------------
    scores_ : tuple of OrderScore
        One per candidate, in the order of ``orders``.
    order_ : int
        The chosen order (highest score; ties to the lower order).
    best_model_ : ChainedModel
        The template with ``order_``, fitted on every training simulation.
    """

    def __init__(self, model: ChainedModel, orders=(2, 3, 4), folds: int = 5, n_jobs: int = 1):
        self.model = model
        self.orders = orders
        self.folds = folds
        self.n_jobs = n_jobs

    def _with_order(self, order: int) -> ChainedModel:
        if self.model.actuator is None:
            raise ValueError("InputOrderSearch needs a ChainedModel whose actuator is an ActuatorModel, got None")
        return clone(self.model).set_params(actuator__input_order=order)

    def fit(self, features: list[Features], y=None) -> "InputOrderSearch":
        """Cross-validate every candidate on ``features`` (the training simulations), then refit the best.

        Parameters
        ----------
        features : list of Features
            The training simulations; folds hold out whole simulations (``y`` is unused).
        """
        orders = check_candidate_orders(self.orders, "orders")
        if not isinstance(self.model, ChainedModel):
            raise ValueError(f"InputOrderSearch needs a ChainedModel template, got {self.model!r}")
        if not hasattr(self.model.actuator, "input_order"):
            raise ValueError(f"the template's actuator {self.model.actuator!r} has no input_order to choose")
        if int(self.n_jobs) != self.n_jobs or self.n_jobs < 1:
            raise ValueError(f"n_jobs must be an integer >= 1, got {self.n_jobs!r}")
        groups = simulation_folds(len(features), self.folds)
        tasks = [(self._with_order(order), held) for order in orders for held in groups]
        if self.n_jobs > 1:
            with ProcessPoolExecutor(min(int(self.n_jobs), len(tasks)), initializer=_hold_features,
                                     initargs=(features,)) as pool:
                gammas = list(pool.map(_fold_gammas, *zip(*tasks)))
        else:
            gammas = [_fold_gammas(model, held, features) for model, held in tasks]
        scores = []
        for j, order in enumerate(orders):
            per_fold = gammas[j * len(groups):(j + 1) * len(groups)]
            scores.append(OrderScore(order, np.array([g[0] for g in per_fold]), np.array([g[1] for g in per_fold])))
            log.info("input order %d: CV Gamma r_dot %.3f, chained xi %.3f (%d folds of simulations)", order,
                     scores[-1].gamma_r_dot.mean(), scores[-1].gamma_xi.mean(), len(groups))
        self.scores_ = tuple(scores)
        best = choose_order(scores)
        self.order_ = best.order
        self.best_model_ = self._with_order(best.order).fit(PhaseSamples.from_features(features))
        log.info("chose input order %d (score min(CV Gamma r_dot, CV Gamma xi) = %.3f)", best.order, best.score)
        return self

    def cv_table(self) -> dict:
        """The JSON-ready record of the search: criterion, folds, the rows of :attr:`scores_` and the choice."""
        return {"criterion": "max of min(mean CV Gamma r_dot, mean CV chained Gamma xi); ties to the lower order",
                "folds": int(self.folds), "candidates": [int(o) for o in self.orders], "chosen": int(self.order_),
                "table": [s.to_mapping() for s in self.scores_]}
