"""Model metrics on held-out simulations (docs/design.md, section 7.8).

* one-step ``Gamma`` for the shape velocity and the body velocity (chained:
  the locomotion model is driven by the actuator model's ``r_dot``);
* the free-running error of the displacement per cycle: the chained model
  runs each held-out schedule from its start and its per-cycle forward
  displacement is compared with the simulation's, over the cycles after the
  warm-up, as ``sum |dx_pred - dx_true| / sum |dx_true|``;
* the prediction error against phase, in ``n_bins`` equal bins.
"""

from __future__ import annotations

import numpy as np

from analysis.cycle.waveforms import parameterisation_of
from analysis.features.extract import Features
from analysis.model.chained import ChainedModel
from analysis.model.data import PhaseSamples
from analysis.model.local import gamma

__all__ = ["one_step_gammas", "free_run_errors", "per_phase_errors", "evaluate_model"]


def one_step_gammas(model: ChainedModel, samples: PhaseSamples) -> dict:
    """One-step Gammas: shape velocity, chained body velocity, and body velocity from measured ``r_dot``.

    ``gamma_xi`` is :meth:`ChainedModel.score`; the others score each local model on its own.
    """
    r_dot, xi = model.predict_rates(samples)
    return {
        "gamma_r_dot": gamma(r_dot, model.actuator_.baseline(samples.phase), samples.r_dot),
        "gamma_xi": gamma(xi, model.locomotion_.baseline(samples.phase), samples.xi),
        "gamma_xi_measured_r_dot": model.locomotion_.score(samples),
    }


def free_run_errors(model: ChainedModel, features: list[Features]) -> dict:
    """Free-running displacement-per-cycle errors of ``model`` on each simulation."""
    per_sim, pred_all, true_all = [], [], []
    for f in features:
        pred = model.simulate(f.cycle_params, parameterisation_of(f.param_names), float(f.u[0]))
        p = pred.cycle_dx_percent[0, f.warmup_cycles:]
        t = f.dx_percent[f.warmup_cycles:]
        pred_all.append(p)
        true_all.append(t)
        per_sim.append({"sim_id": f.sim_id, "dx_pred_percent": p.tolist(), "dx_true_percent": t.tolist(),
                        "rel_error": float(np.abs(p - t).sum() / np.abs(t).sum())})
    p, t = np.concatenate(pred_all), np.concatenate(true_all)
    return {
        "rel_error": float(np.abs(p - t).sum() / np.abs(t).sum()),
        "mean_dx_pred_percent": float(p.mean()),
        "mean_dx_true_percent": float(t.mean()),
        "simulations": per_sim,
    }


def per_phase_errors(model: ChainedModel, samples: PhaseSamples, n_bins: int = 24) -> dict:
    """Mean error norms of the model and of the phase-average baseline in phase bins."""
    r_dot, xi = model.predict_rates(samples)
    base_r = model.actuator_.baseline(samples.phase)
    base_xi = model.locomotion_.baseline(samples.phase)
    bins = np.minimum((samples.phase / (2 * np.pi) * n_bins).astype(int), n_bins - 1)

    def binned(err):
        sums = np.bincount(bins, weights=err, minlength=n_bins)
        counts = np.bincount(bins, minlength=n_bins)
        return np.where(counts > 0, sums / np.maximum(counts, 1), np.nan).tolist()

    return {
        "phase_bin_centres_rad": ((np.arange(n_bins) + 0.5) * 2 * np.pi / n_bins).tolist(),
        "r_dot_model": binned(np.linalg.norm(r_dot - samples.r_dot, axis=1)),
        "r_dot_baseline": binned(np.linalg.norm(base_r - samples.r_dot, axis=1)),
        "xi_model": binned(np.linalg.norm(xi - samples.xi, axis=1)),
        "xi_baseline": binned(np.linalg.norm(base_xi - samples.xi, axis=1)),
    }


def evaluate_model(model: ChainedModel, test_features: list[Features], n_bins: int = 24) -> dict:
    """All metrics of ``model`` on held-out simulations."""
    if not test_features:
        raise ValueError("model metrics need at least one held-out test simulation")
    samples = PhaseSamples.from_features(test_features)
    return {
        **one_step_gammas(model, samples),
        "test_samples": samples.n,
        "test_cycles": int(len(np.unique(samples.group))),
        "free_run": free_run_errors(model, test_features),
        "per_phase": per_phase_errors(model, samples, n_bins),
    }
