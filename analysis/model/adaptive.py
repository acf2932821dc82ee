"""Adaptive local models: one RLS filter per phase window and output (the dissertation's section 2.3, eq. 2.4).

The same windows, limit cycle and Fourier smoothing across phase as the batch
models of :mod:`analysis.model.local`, but each window's coefficients come from a
recursive least-squares filter (:mod:`analysis.model.rls`) that is updated with
every sample whose phase the window covers, in stream order, instead of one
ridge fit. Window ``m`` expands about the nominal gait at its centre
``phi_m``: shape ``theta_r^m``, input ``theta_u^m`` and shape rate
``theta_rdot^m`` (the phase average of ``r_dot``):

* locomotion (per body-velocity component ``k``):
  ``xi_k ~ w_k . [1, delta, delta_dot, delta (x) delta_dot]`` with
  ``delta = r - theta_r^m`` and ``delta_dot = r_dot - theta_rdot^m``
  (dimension ``1 + 2d + d^2``; the terms of :class:`analysis.model.forms.FreeForm`
  plus the intercept);
* actuator (per shape-rate component): the input perturbation in place of the
  shape-rate one, ``r_dot_i ~ w_i . [1, delta, delta_u, delta (x) delta_u]``
  with ``delta_u = u - theta_u^m`` (dimension ``2 + 2d``). Before it is
  smoothed across phase, each window's model is rewritten in the absolute
  monomials ``[1, r, u, r u]`` (the batch actuator model smooths its absolute
  intercept for the same reason: the near-square input's limit cycle has sharp
  features that a low-order series cannot follow).

The filters of one window share their regressor and forgetting factor, so they
share one covariance; this is exactly ``q`` independent filters.

The data sampling rate in phase (``samples_per_cycle``, the config's
``model.rls_samples_per_cycle``): with an integer ``N`` every cycle is
resampled at ``N`` equally spaced phases (:func:`resample_cycles`) before it
updates the filters, so each window gets ``N window_width / n_windows``
updates per cycle and ``lambda_rls`` (per update) sets a memory in cycles that
does not depend on the cycle's duration or the record's output grid; with
None the record's samples update the filters as they come.

Online accuracy (eq. 2.6): before a sample updates the filters, each covering
window predicts it (a-priori) and so does its phase average of the samples
seen; the two predictions are the means over the covering windows, and
``psi_D <- lambda_gamma psi_D + ||pred - y||``, ``psi_T <- lambda_gamma psi_T
+ ||base - y||``, ``Gamma = 1 - psi_D / psi_T``. A sample is skipped while a
covering window has seen nothing. :meth:`reset_gamma` starts a new tally
(e.g. at each iteration of the loop). The phase average behind ``psi_T`` and
:meth:`baseline` is the plain mean of the samples seen since the last
:meth:`rebase` (the "phase-averaged behaviour of the seen data"), not
forgotten.

Rebase when the nominal gait moves to ``theta'`` (:meth:`_RLSWindows.rebase`):
``order="zeroth"`` is eq. 2.8, every window's intercept becomes the old
model's prediction at the new nominal point, ``w'[0] = w . x(theta'^m)`` (for
the locomotion model ``x = [1, dtheta, dtheta_dot, dtheta (x) dtheta_dot]``),
the other weights and the covariance are kept; ``order="exact"`` re-expands
each window's polynomial about the new point (the same intercept, and the
cross terms' share moved into the linear rows), which leaves the predictions
unchanged. Either way the phase average starts again. On the swimmer the
zeroth-order rebase spoils the free-running displacement (docs/adaptive.md),
so the loop's default (``model.rebase``) is exact.

Interface as the batch models (scikit-learn): ``__init__`` stores the
hyperparameters; ``fit(samples, limit_cycle=None)`` starts from zero weights
and ``P_0 = initial_covariance I`` and streams the samples in their order;
``partial_fit(samples)`` continues the stream; ``predict``, ``score`` (Gamma on
given samples, smoothed model), ``baseline`` and ``coefficients`` as in
:mod:`analysis.model.local`, so :class:`analysis.model.chained.ChainedModel` composes
them like the batch models. Learned attributes: ``limit_cycle_``,
``rdot_ref_series_`` (2K + 1, d), ``weights_`` (M, n, q), ``covariance_`` (M, n, n),
``window_updates_`` (M,), ``mean_sum_`` (M, q), ``mean_count_`` (M,), ``psi_`` (2,),
``samples_seen_``, ``x_scale_`` (n,), ``y_scale_`` (q,), ``window_coef_``, ``coef_series_``,
``mean_series_``.
"""

from __future__ import annotations

import logging

import numpy as np

from analysis.features.fourier import evaluate_series, fit_series
from analysis.model.data import PhaseSamples, nominal_rate_series, resample_cycles
from analysis.model.forms import FreeForm, outer_product_terms
from analysis.model.local import ActuatorModel, LimitCycle, LocomotionModel
from analysis.model.rls import check_covariance, check_forgetting, check_samples_per_cycle, rls_update
from analysis.model.windows import check_windows, window_centres, window_members

__all__ = ["AdaptiveActuatorModel", "AdaptiveLocomotionModel"]

log = logging.getLogger(__name__)

FREE = FreeForm()


def _rms(a: np.ndarray) -> np.ndarray:
    """Root mean square of each column (1 where a column is zero or there are no rows)."""
    out = np.sqrt(np.mean(a**2, axis=0)) if len(a) else np.ones(a.shape[1])
    out[~(out > 0)] = 1.0
    return out


class _RLSWindows:
    """Streaming machinery shared by the adaptive actuator and locomotion models.

    Parameters
    ----------
    n_windows, window_width, coefficient_order
        As for the batch models (:class:`analysis.model.local.ActuatorModel`).
    lambda_rls : float
        Forgetting factor of every filter, in (0, 1].
    lambda_gamma : float
        Forgetting factor of the online Gamma (per sample), in (0, 1].
    samples_per_cycle : int or None, default 480
        The data sampling rate in phase that feeds the filters. None: every sample of the stream updates
        the filters as it comes (so a cycle contributes as many updates as its record has samples: on the
        swimmer's 2-minute grid, 60 to 240 for cycles of 2 to 8 h). An integer ``N``: each cycle (group)
        is first resampled at the ``N`` phases ``2 pi (j + 1/2) / N`` (:func:`resample_cycles`), so
        every complete cycle gives every window the same number of updates, ``N window_width /
        n_windows`` when ``N`` is a multiple of ``n_windows`` (the model's memory in cycles is then
        ``1 / (1 - lambda_rls^(N window_width / n_windows))``, whatever the cycle's duration or the
        plant's output grid). The online Gamma and the phase average are tallied on the same stream.
    initial_covariance : float
        ``delta`` of ``P_0 = delta I`` (> 0). The filters run on regressors and targets divided by their
        root mean square over the first batch :meth:`fit` sees (``x_scale_``, ``y_scale_``, fixed
        afterwards, so the stream stays exact RLS): ``delta`` is the prior variance of a weight in those
        units, and ``1 / delta`` acts as a ridge penalty (the batch models standardise too). On the
        swimmer, 40 cycles: held-out Gamma of the locomotion model 0.96, 0.995, 0.997 for 0.1, 1, 100.
    """

    def __init__(self, n_windows: int = 48, window_width: float = 4.0, coefficient_order: int = 23,
                 lambda_rls: float = 0.99, lambda_gamma: float = 0.999, initial_covariance: float = 100.0,
                 samples_per_cycle: int | None = 480):
        self.n_windows = n_windows
        self.window_width = window_width
        self.coefficient_order = coefficient_order
        self.lambda_rls = lambda_rls
        self.lambda_gamma = lambda_gamma
        self.initial_covariance = initial_covariance
        self.samples_per_cycle = samples_per_cycle

    # subclasses define _regressors(s, m_theta_r, m_theta_u, m_theta_rdot) -> (n, p_full), _target(s), _to_smoothed

    def check_params(self) -> None:
        """Raise a ValueError naming the model and the value if a hyperparameter is out of range."""
        check_windows(self.name, self.n_windows, self.window_width, self.coefficient_order)
        check_forgetting(f"{self.name}: lambda_rls", self.lambda_rls)
        check_forgetting(f"{self.name}: lambda_gamma", self.lambda_gamma)
        try:
            check_covariance(self.initial_covariance)
            check_samples_per_cycle(self.samples_per_cycle, self.n_windows)
        except ValueError as exc:
            raise type(exc)(f"{self.name}: {exc}") from None

    def _feed(self, samples: PhaseSamples) -> PhaseSamples:
        """The samples as the filters see them: resampled per cycle if ``samples_per_cycle`` is set."""
        return samples if self.samples_per_cycle is None else resample_cycles(samples, int(self.samples_per_cycle))

    # --- the nominal gait at the window centres ---------------------------------------------------------------

    def _nominal(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        centres = window_centres(self.n_windows)
        theta_r, theta_u = self.limit_cycle_.predict(centres)
        return theta_r, theta_u, evaluate_series(self.rdot_ref_series_, centres)

    def fit(self, samples: PhaseSamples, y=None, limit_cycle: LimitCycle | None = None,
            rdot_series: np.ndarray | None = None):
        """Start from zero weights and stream ``samples`` in their order.

        Parameters
        ----------
        samples : PhaseSamples
            The stream (``y`` is unused: the targets are in the samples).
        limit_cycle : LimitCycle, optional
            The nominal gait to expand about (default: ``LimitCycle()`` fitted on ``samples``).
        rdot_series : ndarray, shape (2K + 1, d), optional
            The nominal shape rate (default: :func:`nominal_rate_series` of ``samples`` at the limit cycle's order).
        """
        self.check_params()
        self.limit_cycle_ = limit_cycle if limit_cycle is not None else LimitCycle().fit(samples)
        self.rdot_ref_series_ = (np.asarray(rdot_series, dtype=float) if rdot_series is not None
                                 else nominal_rate_series(samples, self.limit_cycle_.order))
        M, n, q = self.n_windows, self._n_regressors(samples.dim), self._n_outputs(samples)
        X, Y, _, _ = self._pairs(self._feed(samples))
        self.x_scale_ = _rms(X)
        self.x_scale_[0] = 1.0  # the intercept
        self.y_scale_ = _rms(Y)
        self.weights_ = np.zeros((M, n, q))
        self.covariance_ = np.tile(float(self.initial_covariance) * np.eye(n), (M, 1, 1))
        self.window_updates_ = np.zeros(M, dtype=np.int64)
        self.mean_sum_ = np.zeros((M, q))
        self.mean_count_ = np.zeros(M, dtype=np.int64)
        self.psi_ = np.zeros(2)
        self.samples_seen_ = 0
        return self.partial_fit(samples)

    def partial_fit(self, samples: PhaseSamples, y=None):
        """Update every filter whose window covers each sample's phase, sample by sample; fit if unfitted."""
        if not hasattr(self, "weights_"):
            return self.fit(samples)
        if samples.n:
            self._stream(self._feed(samples))
        self._refresh()
        return self

    def _pairs(self, s: PhaseSamples) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Regressors (n_pairs, n) of every (sample, covering window) pair, sample-major, the targets (n, q),
        and the pairs' sample and window indices."""
        theta_r, theta_u, theta_rdot = self._nominal()
        members = window_members(s.phase, self.n_windows, self.window_width)  # (M, n)
        sample_idx, window_idx = np.nonzero(members.T)  # sample-major: each sample's windows together
        X = self._regressors(s.r[sample_idx], s.r_dot[sample_idx], s.u[sample_idx], theta_r[window_idx],
                             theta_u[window_idx], theta_rdot[window_idx])
        return X, self._target(s), sample_idx, window_idx

    def _stream(self, s: PhaseSamples) -> None:
        lam, lam_g, delta = float(self.lambda_rls), float(self.lambda_gamma), float(self.initial_covariance)
        X, Y, sample_idx, window_idx = self._pairs(s)
        X = X / self.x_scale_
        ys = self.y_scale_
        Y = Y / ys
        bounds = np.searchsorted(sample_idx, np.arange(s.n + 1))
        w, P, count, total = self.weights_, self.covariance_, self.mean_count_, self.mean_sum_
        psi = self.psi_
        for i in range(s.n):
            lo, hi = bounds[i], bounds[i + 1]
            ms = window_idx[lo:hi]
            y = Y[i]
            if np.all(count[ms] > 0):
                pred = np.mean([X[j] @ w[m] for j, m in zip(range(lo, hi), ms)], axis=0)
                base = np.mean(total[ms] / count[ms, None], axis=0)
                psi[0] = lam_g * psi[0] + np.linalg.norm((pred - y) * ys)  # in the target's own units
                psi[1] = lam_g * psi[1] + np.linalg.norm((base - y) * ys)
            for j, m in zip(range(lo, hi), ms):
                w[m], P[m], _ = rls_update(w[m], P[m], X[j], y, lam, delta)
                total[m] += y
                count[m] += 1
                self.window_updates_[m] += 1
        self.samples_seen_ += s.n

    def _refresh(self) -> None:
        """Window coefficients and their Fourier series across phase from the current filters."""
        theta_r, theta_u, _ = self._nominal()
        centres = window_centres(self.n_windows)
        self.window_coef_ = self.weights_ / self.x_scale_[None, :, None] * self.y_scale_[None, None, :]
        empty = int(np.sum(self.window_updates_ == 0))
        if empty:
            log.warning("%s: %d of %d phase windows have no samples yet; their coefficients are zero", self.name,
                        empty, self.n_windows)
        K = self.coefficient_order
        self.coef_series_ = fit_series(centres, self._to_smoothed(self.window_coef_, theta_r, theta_u), K)
        means = self.mean_sum_ / np.maximum(self.mean_count_, 1)[:, None] * self.y_scale_
        self.mean_series_ = fit_series(centres, means, K)
        self.n_features_in_ = self.weights_.shape[1] - 1

    @property
    def online_gamma_(self) -> float:
        """``1 - psi_D / psi_T`` of eq. 2.6 (NaN before any sample was scored)."""
        return float(1.0 - self.psi_[0] / self.psi_[1]) if self.psi_[1] > 0 else float("nan")

    def reset_gamma(self) -> None:
        """Start a new online-Gamma tally (``psi_D = psi_T = 0``)."""
        self.psi_ = np.zeros(2)

    def rebase(self, limit_cycle: LimitCycle, rdot_series: np.ndarray, order: str = "zeroth") -> None:
        """Move the nominal gait to ``limit_cycle`` (and shape rate ``rdot_series``).

        Parameters
        ----------
        limit_cycle : LimitCycle
        rdot_series : ndarray, shape (2K + 1, d)
        order : {"zeroth", "exact"}
            ``"zeroth"`` (eq. 2.8): every window's intercept becomes the current filter's prediction at the
            new nominal point, the other weights and the covariance are kept. ``"exact"``: the window's
            polynomial is re-expanded about the new point, ``w' = B^T w`` and ``P' = B^T P B`` with ``x_old = B
            x_new`` (the regressors are polynomials of degree two in the perturbations, so ``B`` is exact and
            the predictions do not change; the intercept is the same as eq. 2.8's). The phase average
            (baseline) and the online Gamma start again either way.
        """
        if order not in ("zeroth", "exact"):
            raise ValueError(f"{self.name}: rebase order must be 'zeroth' or 'exact', got {order!r}")
        old_r, old_u, old_rdot = self._nominal()
        centres = window_centres(self.n_windows)
        new_r, new_u = limit_cycle.predict(centres)
        new_rdot = evaluate_series(np.asarray(rdot_series, dtype=float), centres)
        X = self._regressors(new_r, new_rdot, new_u, old_r, old_u, old_rdot) / self.x_scale_  # (M, n), old expansion
        if order == "zeroth":
            self.weights_[:, 0, :] = np.einsum("mn,mnq->mq", X, self.weights_)
        else:
            # B from points where both expansions are evaluated: x_old = B x_new holds exactly (same polynomial
            # space), so a least-squares solve on more points than regressors recovers it to round-off
            rng = np.random.default_rng(0)
            d = new_r.shape[1]
            for m in range(self.n_windows):
                k = 4 * X.shape[1]
                r = new_r[m] + rng.normal(size=(k, d))
                rd = new_rdot[m] + rng.normal(size=(k, d))
                u = new_u[m] + rng.normal(size=k)
                x_old = self._regressors(r, rd, u, old_r[m], old_u[m], old_rdot[m]) / self.x_scale_
                x_new = self._regressors(r, rd, u, new_r[m], new_u[m], new_rdot[m]) / self.x_scale_
                Bt, *_ = np.linalg.lstsq(x_new, x_old, rcond=None)  # x_old = x_new @ B^T
                self.weights_[m] = Bt @ self.weights_[m]
                P = Bt @ self.covariance_[m] @ Bt.T
                self.covariance_[m] = 0.5 * (P + P.T)
        self.limit_cycle_ = limit_cycle
        self.rdot_ref_series_ = np.asarray(rdot_series, dtype=float)
        self.mean_sum_[:] = 0.0
        self.mean_count_[:] = 0
        self.reset_gamma()
        self._refresh()


class AdaptiveActuatorModel(_RLSWindows, ActuatorModel):
    """Shape velocity, one RLS filter per window and shape-rate component (see the module docstring).

    Parameters: ``n_windows``, ``window_width``, ``coefficient_order``, ``lambda_rls``, ``lambda_gamma``,
    ``initial_covariance``, ``samples_per_cycle`` (:class:`_RLSWindows`). ``window_coef_`` (M, 2 + 2d, d) in the
    window's expansion ``[1, delta, delta_u, delta (x) delta_u]``; ``coef_series_`` in the absolute
    monomials ``[1, r, u, r u]``.
    """

    name = "adaptive actuator model"
    input_order = 1  # fixed terms: no input powers and no input rate (the batch model's options)
    input_rate = False

    def _n_regressors(self, d: int) -> int:
        return 2 + 2 * d

    def _n_outputs(self, s: PhaseSamples) -> int:
        return s.dim

    def _target(self, s: PhaseSamples) -> np.ndarray:
        return s.r_dot

    def _regressors(self, r, r_dot, u, theta_r, theta_u, theta_rdot) -> np.ndarray:
        dr = r - theta_r
        du = (np.asarray(u) - theta_u)[..., None]
        return np.concatenate([np.ones(dr.shape[:-1] + (1,)), dr, du, outer_product_terms(dr, du)], axis=-1)

    def _to_smoothed(self, coef: np.ndarray, theta_r: np.ndarray, theta_u: np.ndarray) -> np.ndarray:
        d = theta_r.shape[1]
        c0, c_r, c_u, c_x = coef[:, 0], coef[:, 1:1 + d], coef[:, 1 + d], coef[:, 2 + d:]
        tu = theta_u[:, None]
        out = np.empty_like(coef)
        out[:, 0] = c0 - np.einsum("mj,mjq->mq", theta_r, c_r) - tu * c_u + tu * np.einsum("mj,mjq->mq", theta_r, c_x)
        out[:, 1:1 + d] = c_r - theta_u[:, None, None] * c_x
        out[:, 1 + d] = c_u - np.einsum("mj,mjq->mq", theta_r, c_x)
        out[:, 2 + d:] = c_x
        return out

    def fit(self, samples: PhaseSamples, y=None, limit_cycle: LimitCycle | None = None,
            rdot_series: np.ndarray | None = None) -> "AdaptiveActuatorModel":
        """See :meth:`_RLSWindows.fit`."""
        return _RLSWindows.fit(self, samples, y, limit_cycle, rdot_series)

    def rate(self, phase: np.ndarray, r: np.ndarray, u: np.ndarray, u_dot: np.ndarray | None = None) -> np.ndarray:
        """Predicted ``r_dot`` (..., d) at phases (...), shapes (..., d) and inputs (...); ``u_dot`` is unused."""
        u = np.asarray(u, dtype=float)[..., None]
        return self._apply(phase, np.concatenate([r, u, r * u], axis=-1))

    def affine_terms(self, phase: np.ndarray, u: np.ndarray,
                     u_dot: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``r_dot = a + E r`` at fixed phase and input: ``a`` (..., d) and ``E`` (..., d, d); ``u_dot`` is unused."""
        c = self.coefficients(phase)
        d = c.shape[-1]
        u = np.asarray(u, dtype=float)
        E = np.swapaxes(c[..., 1:1 + d, :] + u[..., None, None] * c[..., 2 + d:, :], -1, -2)
        return c[..., 0, :] + c[..., 1 + d, :] * u[..., None], E


class AdaptiveLocomotionModel(_RLSWindows, LocomotionModel):
    """Body velocity, one RLS filter per window and body-velocity component (eq. 2.4; see the module docstring).

    Parameters: ``n_windows``, ``window_width``, ``coefficient_order``, ``lambda_rls``, ``lambda_gamma``,
    ``initial_covariance``, ``samples_per_cycle`` (:class:`_RLSWindows`). The terms are those of
    :class:`analysis.model.forms.FreeForm` with the window's nominal shape rate as its reference rate;
    ``window_coef_`` (M, 1 + 2d + d^2, 3), intercept row first.
    """

    name = "adaptive locomotion model"
    form = FREE

    def _n_regressors(self, d: int) -> int:
        return 1 + 2 * d + d * d

    def _n_outputs(self, s: PhaseSamples) -> int:
        return s.xi.shape[1]

    def _target(self, s: PhaseSamples) -> np.ndarray:
        return s.xi

    def _regressors(self, r, r_dot, u, theta_r, theta_u, theta_rdot) -> np.ndarray:
        terms = FREE.design(r - theta_r, r_dot, theta_rdot)
        return np.concatenate([np.ones(terms.shape[:-1] + (1,)), terms], axis=-1)

    def _to_smoothed(self, coef: np.ndarray, theta_r: np.ndarray, theta_u: np.ndarray) -> np.ndarray:
        return coef

    def fit(self, samples: PhaseSamples, y=None, limit_cycle: LimitCycle | None = None,
            rdot_series: np.ndarray | None = None) -> "AdaptiveLocomotionModel":
        """See :meth:`_RLSWindows.fit`."""
        return _RLSWindows.fit(self, samples, y, limit_cycle, rdot_series)
