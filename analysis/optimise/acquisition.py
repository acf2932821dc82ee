"""The next cycle to verify: expected improvement on a Gaussian process of the model's error (docs/design.md, section 8).

The chained model predicts ``F`` everywhere in the box but with a bias; the verification runs measure ``F``
exactly where they ran. :class:`ResidualGP` is a Gaussian process on the verified ``F`` whose prior mean is
a given function (the model's prediction, or zero): it fits the residual ``F_verified - prior`` with a
Matern 5/2 kernel, one length scale per parameter from ``10 p`` points on and one shared length scale
below, and a small white-noise term (the measured ``F`` has a ripple: cycle boundaries fall between
output samples). :func:`propose` maximises the expected improvement over the best verified ``F`` in the
box's unit cube or a rectangle of it.

The sampled simulations' cycles can join the process as a second, noisy source: each perturbed cycle of a
training or test simulation is a measured ``F`` at its own parameters, though not a periodic one (it starts
from the state the cycle before it left). On the crawler's first 4 training and 1 test simulations their ``F``
correlates with the periodic ``F`` at the same parameters at 0.80 (rank 0.80), with no mean offset and an
RMS difference of 0.37 % body length per cycle (docs/benchmarks.md): one such cycle is worth less than a
verification but costs a quarter of one. They enter with one extra variance, the candidate of
:data:`SAMPLED_NOISE_FRACTIONS` of highest marginal likelihood, and stay only if with them the process predicts
each verified cycle left out better than without them; the incumbent and the trust region use verified cycles
only.

Coordinates are box-normalised, ``z = (p - low) / width``, so the length scales are fractions of the box.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.linalg import solve_triangular
from scipy.optimize import minimize
from scipy.stats import norm, qmc
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel

LENGTH_SCALE_BOUNDS = (0.05, 20.0)
"""Bounds of each length scale, unit-cube fractions: below a twentieth of the box a process only interpolates."""

__all__ = ["Prior", "ResidualGP", "Proposal", "expected_improvement", "propose", "SAMPLED_NOISE_FRACTIONS"]

SAMPLED_NOISE_FRACTIONS = (0.01, 0.03, 0.1, 0.3, 1.0)
"""Candidate variances of a sampled cycle's ``F`` about the periodic ``F``, as fractions of the variance of all
the process's ``F``, among which the marginal likelihood chooses."""

FD_STEP = 1e-3
"""Finite-difference step of the expected improvement's gradient, in unit-cube coordinates."""

Prior = Callable[[np.ndarray], np.ndarray]
"""A prior mean: unit-cube points of shape (m, p) to ``F`` of shape (m,)."""


def zero_prior(z: np.ndarray) -> np.ndarray:
    """The prior mean of a plain GP: zero everywhere, shape (m,)."""
    return np.zeros(np.atleast_2d(z).shape[0])


def expected_improvement(mean: np.ndarray, sd: np.ndarray, best: float) -> np.ndarray:
    """Expected improvement of a normal ``N(mean, sd^2)`` over ``best`` (maximisation), same shape as ``mean``.

    ``E[max(Y - best, 0)] = sd (u Phi(u) + phi(u))`` with ``u = (mean - best) / sd``; where ``sd`` is 0 it is
    ``max(mean - best, 0)``.
    """
    mean, sd = np.asarray(mean, dtype=float), np.asarray(sd, dtype=float)
    out = np.maximum(mean - best, 0.0)
    pos = sd > 0
    u = (mean[pos] - best) / sd[pos]
    out[pos] = sd[pos] * (u * norm.cdf(u) + norm.pdf(u))
    return out


def _leave_one_out_log_density(gp: GaussianProcessRegressor, n: int) -> float:
    """Sum of the log predictive densities of the first ``n`` training points of a fitted process, each left out
    (closed form: mean residual ``[K^-1 y]_i / [K^-1]_ii``, variance ``1 / [K^-1]_ii``)."""
    L_inv = solve_triangular(gp.L_, np.eye(gp.L_.shape[0]), lower=True)
    precision = np.sum(L_inv[:, :n] ** 2, axis=0)
    residual = gp.alpha_[:n] / precision
    return float(np.sum(0.5 * np.log(precision / (2 * np.pi)) - 0.5 * residual ** 2 * precision))


class ResidualGP:
    """A Gaussian process of ``F`` whose prior mean is ``prior``, fitted to verified cycles.

    Parameters
    ----------
    prior : callable, optional
        Prior mean ``F`` of unit-cube points (m, p) -> (m,); None: zero (a plain GP on ``F``).
    length_scale : float
        Initial length scale (unit-cube fraction) of every parameter. With fewer than ``p + 2`` points the
        hyperparameters stay at their initial values (amplitude: the mean squared residual); from ``p + 2``
        on they maximise the marginal likelihood.
    noise_bounds : tuple of float
        Bounds of the white-noise variance, (% body length per cycle)^2.
    restarts : int
        Restarts of the marginal-likelihood optimiser (scikit-learn's ``n_restarts_optimizer``).
    seed : int
        Seeds the restarts.
    isotropic_below : int
        Points per parameter below which the kernel has one length scale for every parameter (from
        ``isotropic_below * p`` points on, one per parameter). With few points the marginal likelihood of
        an ARD kernel swings its length scales between their bounds and the process becomes sure where it
        has no data; on the crawler's verified cycles one shared length scale predicts held-out cycles
        better up to about 80 points (``benchmarks/tools/gp_calibration.py``).
    scale_prior : bool
        Fit the prior's level and scale to the data: the mean is ``a + b prior(z)`` with ``a`` and
        ``b >= 0`` by least squares on the verified ``F`` (from 3 points on; before, ``a = 0, b = 1``).
        A model whose landscape has the right shape but the wrong size (it predicts 3 times the
        verified ``F``) then still places the process's mean.

    Attributes
    ----------
    gp_ : sklearn.gaussian_process.GaussianProcessRegressor
        Fitted to the residuals minus their mean.
    offset_ : float
        Mean residual (the GP's constant mean on top of the prior).
    prior_shift_, prior_scale_ : float
        ``a`` and ``b`` of the prior's mean ``a + b prior(z)`` (0 and 1 unless ``scale_prior``).
    z_, F_ : ndarray
        The verified points (n, p) and their ``F`` (n,).
    z_sampled_, F_sampled_ : ndarray
        The sampled cycles' points (m, p) and ``F`` (m,); m = 0 without them.
    sampled_noise_ : float or None
        The variance the sampled cycles entered with, (% body length per cycle)^2; None without them or when
        the process predicts the verified cycles better without them (they were left out).
    hyperparameters_fitted_ : bool
        Whether the kernel's hyperparameters maximise the marginal likelihood (from ``p + 2`` points) or
        are the initial ones.
    """

    def __init__(self, prior: Prior | None = None, length_scale: float = 0.3,
                 noise_bounds: tuple[float, float] = (1e-12, 1e-2), restarts: int = 3, seed: int = 0,
                 scale_prior: bool = False, isotropic_below: int = 10):
        self.prior = prior
        self.length_scale = length_scale
        self.isotropic_below = isotropic_below
        self.noise_bounds = noise_bounds
        self.restarts = restarts
        self.seed = seed
        self.scale_prior = scale_prior

    def _raw_prior(self, z: np.ndarray) -> np.ndarray:
        return (self.prior or zero_prior)(np.atleast_2d(z))

    def prior_mean(self, z: np.ndarray) -> np.ndarray:
        """The fitted prior mean ``a + b prior(z)`` at unit-cube points (m, p): shape (m,)."""
        return self.prior_shift_ + self.prior_scale_ * self._raw_prior(z)

    @property
    def length_scales_(self) -> np.ndarray:
        """The fitted kernel's length scales, unit-cube fractions, shape (p,) (all equal below
        ``isotropic_below * p`` points)."""
        return np.broadcast_to(np.asarray(self.gp_.kernel_.k1.k2.length_scale, dtype=float),
                               (self.z_.shape[1],)).copy()

    def fit(self, z: np.ndarray, F: np.ndarray, z_sampled: np.ndarray | None = None,
            F_sampled: np.ndarray | None = None) -> ResidualGP:
        """Fit to unit-cube points ``z`` (n, p) with verified ``F`` (n,), n >= 1, and optionally sampled cycles.

        Parameters
        ----------
        z, F : ndarray, shapes (n, p) and (n,)
            Verified cycles.
        z_sampled, F_sampled : ndarray, shapes (m, p) and (m,), optional
            Sampled (non-periodic) cycles: a second source with its own noise (module docstring).

        Raises
        ------
        ValueError
            If the shapes disagree, there is no verified point, or a value is not finite.
        """
        z, F = np.atleast_2d(np.asarray(z, dtype=float)), np.asarray(F, dtype=float).ravel()
        if z.shape[0] != F.shape[0] or z.shape[0] == 0:
            raise ValueError(f"need n >= 1 points and n values, got points of shape {z.shape} and {F.shape[0]} "
                             "values")
        if not (np.isfinite(z).all() and np.isfinite(F).all()):
            raise ValueError("verified points and F must be finite")
        n, p = z.shape
        zs = np.zeros((0, p)) if z_sampled is None else np.atleast_2d(np.asarray(z_sampled, dtype=float))
        Fs = np.zeros(0) if F_sampled is None else np.asarray(F_sampled, dtype=float).ravel()
        if zs.shape != (Fs.shape[0], p):
            raise ValueError(f"need sampled points of shape (m, {p}) and m values, got points of shape {zs.shape} "
                             f"and {Fs.shape[0]} values")
        if not (np.isfinite(zs).all() and np.isfinite(Fs).all()):
            raise ValueError("sampled points and F must be finite")
        m = self._raw_prior(z)
        self.prior_shift_, self.prior_scale_ = 0.0, 1.0
        if self.scale_prior and n >= 3 and np.ptp(m) > 0:
            (b, a), *_ = np.linalg.lstsq(np.column_stack([m, np.ones(n)]), F, rcond=None)
            if b < 0:  # a model that ranks the cycles backwards is no shape: keep only its level
                b, a = 0.0, float(F.mean())
            self.prior_shift_, self.prior_scale_ = float(a), float(b)
        z_all = np.vstack([z, zs])
        r_all = np.concatenate([F, Fs]) - self.prior_mean(z_all)
        ard = n >= self.isotropic_below * p  # the sampled cycles are too noisy to pin p length scales
        # the sampled cycles' variance is the candidate of highest marginal likelihood; they then stay only if
        # with them the process predicts each verified cycle left out better than without them
        fits = []
        for fraction in (None,) + (SAMPLED_NOISE_FRACTIONS if Fs.size else ()):
            rows = n if fraction is None else n + Fs.size
            r = r_all[:rows]
            offset = float(r.mean())
            # the amplitude: the residuals' spread, or with too few points for it their mean square
            scale = max(float(np.var(r)) if rows >= p + 2 else float(np.mean(r ** 2)), 1e-8)
            kernel = (ConstantKernel(scale, (1e-10, 1e2))
                      * Matern(np.full(p, self.length_scale) if ard else self.length_scale, LENGTH_SCALE_BOUNDS,
                               nu=2.5)
                      + WhiteKernel(float(np.clip(1e-4 * scale, *self.noise_bounds)), self.noise_bounds))
            noise = None if fraction is None else fraction * max(float(np.var(r)), 1e-8)
            alpha = 1e-10 if noise is None else np.concatenate([np.full(n, 1e-10), np.full(Fs.size, noise)])
            # fewer than p + 2 points cannot pin p + 2 hyperparameters: keep the initial ones
            fit_hyper = rows >= p + 2
            gp = GaussianProcessRegressor(kernel, alpha=alpha, normalize_y=False,
                                          optimizer="fmin_l_bfgs_b" if fit_hyper else None,
                                          n_restarts_optimizer=self.restarts if fit_hyper else 0,
                                          random_state=self.seed)
            with warnings.catch_warnings():
                # a hyperparameter on its bound (a flat direction: a length scale of 20 boxes) is a fit, not a failure
                warnings.simplefilter("ignore", ConvergenceWarning)
                gp.fit(z_all[:rows], r - offset)
            fits.append((gp, noise, offset, fit_hyper))
        best = fits[0]
        if Fs.size:
            with_sampled = max(fits[1:], key=lambda fit: fit[0].log_marginal_likelihood_value_)
            if _leave_one_out_log_density(with_sampled[0], n) > _leave_one_out_log_density(best[0], n):
                best = with_sampled
        self.gp_, self.sampled_noise_, self.offset_, self.hyperparameters_fitted_ = best
        self.z_, self.F_ = z, F
        self.z_sampled_, self.F_sampled_ = zs, Fs
        return self

    def predict(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Posterior mean and standard deviation of ``F`` at unit-cube points (m, p): two arrays (m,)."""
        z = np.atleast_2d(np.asarray(z, dtype=float))
        mean, sd = self.gp_.predict(z, return_std=True)
        return mean + self.offset_ + self.prior_mean(z), sd


@dataclass(frozen=True)
class Proposal:
    """The unit-cube point of highest expected improvement and what the GP says there.

    Attributes
    ----------
    z : ndarray, shape (p,)
    expected_improvement, mean, sd, prior : float
        At ``z``: the expected improvement over ``best``, the posterior mean and standard deviation of
        ``F``, and the prior mean.
    best : float
        The best verified ``F`` it improves on.
    """

    z: np.ndarray
    expected_improvement: float
    mean: float
    sd: float
    prior: float
    best: float


def propose(gp: ResidualGP, best: float, seed: int = 0, candidates: int = 256, local_starts: int = 3,
            low: np.ndarray | None = None, high: np.ndarray | None = None) -> Proposal:
    """Maximise the expected improvement of ``gp`` over ``best`` in the rectangle ``[low, high]`` of the unit cube.

    ``candidates`` scrambled Sobol points of the rectangle and as many Gaussian perturbations (sd 0.05 of
    its edges) of the best training point are scored; L-BFGS-B refines the ``local_starts`` best of them
    (central differences of step :data:`FD_STEP`, batched).

    Parameters
    ----------
    gp : ResidualGP
        Fitted.
    best : float
        The incumbent's verified ``F``.
    seed : int
        Seeds the Sobol points and the perturbations.
    candidates, local_starts : int
    low, high : ndarray, shape (p,), optional
        The rectangle searched (a trust region, :func:`analysis.optimise.trust_region.trust_bounds`);
        None: the whole unit cube.

    Returns
    -------
    Proposal
    """
    p = gp.z_.shape[1]
    low = np.zeros(p) if low is None else np.asarray(low, dtype=float)
    high = np.ones(p) if high is None else np.asarray(high, dtype=float)
    if low.shape != (p,) or high.shape != (p,) or np.any(low < 0) or np.any(high > 1) or np.any(low > high):
        raise ValueError(f"need 0 <= low <= high <= 1 of shape ({p},), got low {low.tolist()} and high {high.tolist()}")
    rng = np.random.default_rng(seed)
    incumbent = np.clip(gp.z_[np.argmax(gp.F_)], low, high)
    pool = np.vstack([low + (high - low) * qmc.Sobol(p, seed=rng).random(candidates),
                      np.clip(incumbent + 0.05 * (high - low) * rng.standard_normal((candidates, p)), low, high)])

    def ei(z):
        mean, sd = gp.predict(z)
        return expected_improvement(mean, sd, best)

    def negative_ei_and_gradient(z):
        # central differences (one-sided at a bound), all 2 p + 1 points in one batched prior call
        lo, hi = np.clip(z - FD_STEP, low, high), np.clip(z + FD_STEP, low, high)
        points = np.vstack([z, z + np.diag(hi - z), z + np.diag(lo - z)])
        values = ei(points)
        span = hi - lo
        return -values[0], np.where(span > 0, -(values[1:p + 1] - values[p + 1:]) / np.where(span > 0, span, 1.0), 0.0)

    scores = ei(pool)
    ends = []
    for z0 in pool[np.argsort(-scores)[:local_starts]]:
        res = minimize(negative_ei_and_gradient, z0, jac=True, method="L-BFGS-B", bounds=list(zip(low, high)),
                       options={"maxiter": 50})
        ends.append((float(-res.fun), np.clip(res.x, low, high)))
    ends.append((float(scores.max()), pool[np.argmax(scores)]))
    value, z = max(ends, key=lambda e: e[0])
    mean, sd = gp.predict(z)
    return Proposal(z=z, expected_improvement=value, mean=float(mean[0]), sd=float(sd[0]),
                    prior=float(gp.prior_mean(z)[0]), best=float(best))
