"""Local linear models in phase windows, smoothed across phase (DESIGN section 7).

The phase circle carries ``n_windows`` equally spaced window centres
``phi_m = 2 pi m / n_windows``; window ``m`` holds the samples within
``window_width / 2`` window spacings of ``phi_m`` (``window_width > 1``
makes neighbouring windows overlap). Each window is a Taylor expansion about
a fixed point on the limit cycle, ``theta_r(phi_m)`` and ``theta_u(phi_m)``:

* actuator:   ``r_dot ~ D + E_r dr + E_u du`` with ``dr = r - theta_r(phi_m)``,
  ``du = u - theta_u(phi_m)``;
* locomotion: ``xi_k ~ C_k + B_k dr + G_k drdot + H_k : (dr outer drdot)`` with
  ``drdot = r_dot - mean_window(r_dot)``. For ``xi = -A(r) r_dot`` the
  coefficient ``G_k`` estimates ``-A_k`` at the window's limit-cycle shape, so
  :meth:`LocomotionModel.connection` returns ``-G`` in the convention of
  DESIGN section 6.

Two forms of the locomotion model (``form``):

``"kinematic"`` (default)
    ``C_k`` and ``B_k`` are not free: as in the dissertation (eq. 4.3),
    ``C_k = G_k rdot_bar`` and ``B_k = H_k rdot_bar``, which collapses the
    model to ``xi_k ~ (G_k + H_k dr) r_dot`` with no intercept, the
    first-order Taylor model of a principally kinematic system.
``"free"``
    All four terms are fitted independently. With one low-bandwidth input
    this cannot identify ``G``: the actuator makes ``r_dot`` a (near) linear
    function of ``r`` and ``u``, so ``dr`` and ``drdot`` are collinear inside a
    window and only combinations of ``B`` and ``G`` are determined. On the
    default swimmer the free form predicts ``xi`` well (Gamma ~ 0.9) but its
    ``G`` misses the true connection by over 100 %; the kinematic form
    recovers it to a few per cent.

Each window is fitted by ridge regression; one penalty per model is chosen
from ``alphas`` by ``cv_folds``-fold cross-validation in which a cycle is
never split. Every coefficient is then fitted across the window centres by a
Fourier series of order ``coefficient_order``, so the model can be queried at
any phase (the fixed point moves with it: ``theta_r(phi)``). The zeroth-order
(phase-average) baseline of the Gamma metric is the Fourier-smoothed window
mean of the target.
"""

from __future__ import annotations

import numpy as np

from analysis.fourier import evaluate_series, fit_series
from analysis.ridge import grouped_cv_errors, ridge_path
from analysis.samples import PhaseSamples

__all__ = ["LimitCycle", "ActuatorModel", "LocomotionModel", "gamma", "window_centres", "window_members"]

DEFAULT_ALPHAS = (1e-8, 1e-6, 1e-4, 1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0)


def window_centres(n_windows: int) -> np.ndarray:
    """Window centres ``2 pi m / n_windows`` (rad), shape (n_windows,)."""
    return 2 * np.pi * np.arange(n_windows) / n_windows


def window_members(phase: np.ndarray, n_windows: int, width: float) -> np.ndarray:
    """Membership of each sample in each window, bool array of shape (n_windows, n).

    ``width`` is the window's full width in window spacings.
    """
    half = 0.5 * width * 2 * np.pi / n_windows
    dist = np.abs(np.angle(np.exp(1j * (phase[None, :] - window_centres(n_windows)[:, None]))))
    return dist <= half + 1e-12


def gamma(pred: np.ndarray, base: np.ndarray, truth: np.ndarray) -> float:
    """``1 - sum ||pred - truth|| / sum ||base - truth||`` over rows (DESIGN section 7.8)."""
    num = np.linalg.norm(np.atleast_2d((pred - truth).T).T, axis=1).sum()
    den = np.linalg.norm(np.atleast_2d((base - truth).T).T, axis=1).sum()
    if den == 0:
        raise ValueError("the phase-average baseline is exact on these samples; Gamma is undefined")
    return float(1.0 - num / den)


class LimitCycle:
    """Phase-averaged shape and input as Fourier series of order ``order``.

    Learned attributes: ``r_series_`` (2 order + 1, d) and ``u_series_`` (2 order + 1,).
    """

    def __init__(self, order: int = 10):
        self.order = order

    def fit(self, samples: PhaseSamples) -> "LimitCycle":
        if int(self.order) != self.order or self.order < 1:
            raise ValueError(f"limit-cycle order must be a positive integer, got {self.order!r}")
        self.r_series_ = fit_series(samples.phase, samples.r, self.order)
        self.u_series_ = fit_series(samples.phase, samples.u, self.order)
        return self

    def predict(self, phase: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``theta_r(phase)`` (..., d) and ``theta_u(phase)`` (...)."""
        return evaluate_series(self.r_series_, phase), evaluate_series(self.u_series_, phase)


class _WindowedModel:
    """Shared machinery: windows, grouped-CV ridge, Fourier smoothing of coefficients."""

    def __init__(self, n_windows: int = 48, window_width: float = 2.0, coefficient_order: int = 16,
                 limit_cycle_order: int = 10, alphas=DEFAULT_ALPHAS, cv_folds: int = 10, cv_seed: int = 0):
        self.n_windows = n_windows
        self.window_width = window_width
        self.coefficient_order = coefficient_order
        self.limit_cycle_order = limit_cycle_order
        self.alphas = alphas
        self.cv_folds = cv_folds
        self.cv_seed = cv_seed

    # subclasses define: _design(samples, theta_r, theta_u, rdot_ref) -> X, _target(samples) -> Y
    name = "model"
    _fit_intercept = True

    def _check_params(self) -> None:
        M, K = self.n_windows, self.coefficient_order
        if int(M) != M or M < 3:
            raise ValueError(f"{self.name}: n_windows must be an integer >= 3, got {M!r}")
        if not 1.0 <= self.window_width <= M:
            raise ValueError(f"{self.name}: window_width must be in [1, n_windows] window spacings, "
                             f"got {self.window_width!r}")
        if int(K) != K or not 0 <= K <= (M - 1) // 2:
            raise ValueError(f"{self.name}: coefficient_order must be an integer in [0, {(M - 1) // 2}] "
                             f"for {M} windows, got {K!r}")
        alphas = np.asarray(self.alphas, dtype=float)
        if alphas.ndim != 1 or alphas.size == 0 or np.any(alphas < 0):
            raise ValueError(f"{self.name}: alphas must be a non-empty list of penalties >= 0, got {self.alphas!r}")
        if int(self.cv_folds) != self.cv_folds or self.cv_folds < 2:
            raise ValueError(f"{self.name}: cv_folds must be an integer >= 2, got {self.cv_folds!r}")

    def _fit_windows(self, samples: PhaseSamples, limit_cycle: LimitCycle | None) -> None:
        self._check_params()
        self.limit_cycle_ = limit_cycle if limit_cycle is not None else LimitCycle(self.limit_cycle_order).fit(samples)
        centres = window_centres(self.n_windows)
        members = window_members(samples.phase, self.n_windows, self.window_width)
        theta_r, theta_u = self.limit_cycle_.predict(centres)
        blocks, means, rdot_means = [], [], []
        for m in range(self.n_windows):
            sub = samples.subset(members[m])
            rdot_ref = sub.r_dot.mean(0) if sub.n else np.zeros(samples.dim)
            X = self._design(sub, theta_r[m], theta_u[m], rdot_ref)
            need = X.shape[1] + 2
            if sub.n < need or len(np.unique(sub.group)) < 2:
                raise ValueError(
                    f"{self.name}: phase window {m} (centre {centres[m]:.3f} rad, width "
                    f"{self.window_width:g} spacings) has {sub.n} samples from {len(np.unique(sub.group))} "
                    f"cycles; at least {need} samples from 2 cycles are needed. Use fewer or wider windows."
                )
            blocks.append((X, self._target(sub), sub.group))
            means.append(self._target(sub).mean(0))
            rdot_means.append(rdot_ref)
        alphas = np.asarray(self.alphas, dtype=float)
        if alphas.size > 1:
            self.cv_errors_ = grouped_cv_errors(blocks, alphas, self.cv_folds, self.cv_seed, self._fit_intercept)
            self.alpha_ = float(alphas[int(np.argmin(self.cv_errors_))])
        else:
            self.cv_errors_ = np.full(1, np.nan)
            self.alpha_ = float(alphas[0])
        coefs = []
        for X, Y, _ in blocks:
            b, W = ridge_path(X, Y, np.array([self.alpha_]), self._fit_intercept)
            coefs.append(np.vstack([b[0][None, :], W[0]]))
        self.window_coef_ = np.stack(coefs)  # (M, 1 + p, q)
        self.window_counts_ = members.sum(1)
        K = self.coefficient_order
        self.coef_series_ = fit_series(centres, self._to_smoothed(self.window_coef_, theta_r, theta_u), K)
        self.mean_series_ = fit_series(centres, np.stack(means), K)
        self.rdot_ref_series_ = fit_series(centres, np.stack(rdot_means), K)
        self.n_features_in_ = self.window_coef_.shape[1] - 1

    def _to_smoothed(self, coef: np.ndarray, theta_r: np.ndarray, theta_u: np.ndarray) -> np.ndarray:
        """Window coefficients in the form that is smoothed across phase (identity by default)."""
        return coef

    def coefficients(self, phase: np.ndarray) -> np.ndarray:
        """Smoothed coefficients at ``phase``: shape phase.shape + (1 + p, q), intercept first."""
        return evaluate_series(self.coef_series_, phase)

    def baseline(self, phase: np.ndarray) -> np.ndarray:
        """Zeroth-order (phase-average) prediction of the target at ``phase``."""
        return evaluate_series(self.mean_series_, phase)

    def _apply(self, phase: np.ndarray, X: np.ndarray) -> np.ndarray:
        c = self.coefficients(phase)
        return c[..., 0, :] + np.einsum("...p,...pq->...q", X, c[..., 1:, :])


class ActuatorModel(_WindowedModel):
    """Shape velocity from shape and input: ``r_dot ~ D + E_r dr + E_u du`` per phase window.

    Learned attributes: ``limit_cycle_``, ``alpha_``, ``cv_errors_``, ``window_coef_`` (M, 1 + d + 1, d),
    ``coef_series_``, ``mean_series_``.

    Across phase the model smooths the absolute intercept
    ``D' = D - E_r theta_r - E_u theta_u`` rather than ``D``: each window's fit is
    unchanged, but ``D`` inherits the sharp features of a near-square input's
    limit cycle, which a low-order series cannot follow, while ``D'`` is
    constant for a linear time-invariant actuator. Predictions are then
    ``r_dot = D'(phi) + E_r(phi) r + E_u(phi) u``.
    """

    name = "actuator model"

    def _to_smoothed(self, coef: np.ndarray, theta_r: np.ndarray, theta_u: np.ndarray) -> np.ndarray:
        d = theta_r.shape[1]
        out = coef.copy()
        out[:, 0, :] -= np.einsum("mj,mji->mi", theta_r, coef[:, 1:1 + d, :]) + theta_u[:, None] * coef[:, 1 + d, :]
        return out

    def _design(self, s: PhaseSamples, theta_r, theta_u, rdot_ref) -> np.ndarray:
        return np.column_stack([s.r - theta_r, s.u - theta_u])

    def _target(self, s: PhaseSamples) -> np.ndarray:
        return s.r_dot

    def fit(self, samples: PhaseSamples, limit_cycle: LimitCycle | None = None) -> "ActuatorModel":
        """Fit every window; ``limit_cycle`` defaults to one fitted on ``samples``."""
        self._fit_windows(samples, limit_cycle)
        return self

    def rate(self, phase: np.ndarray, r: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Predicted ``r_dot`` (..., d) at phases (...), shapes (..., d) and inputs (...)."""
        return self._apply(phase, np.concatenate([r, np.asarray(u)[..., None]], axis=-1))

    def affine_terms(self, phase: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``r_dot = a + E r`` at fixed phase and input: ``a`` (..., d) and ``E`` (..., d, d)."""
        c = self.coefficients(phase)
        d = c.shape[-1]
        E = np.swapaxes(c[..., 1:1 + d, :], -1, -2)  # E[i, j] = d r_dot_i / d r_j
        return c[..., 0, :] + c[..., 1 + d, :] * np.asarray(u)[..., None], E

    def predict(self, samples: PhaseSamples) -> np.ndarray:
        """One-step ``r_dot`` predictions (n, d) from measured shape, input and phase."""
        return self.rate(samples.phase, samples.r, samples.u)

    def score(self, samples: PhaseSamples) -> float:
        """``Gamma`` of the shape velocity against the phase-average baseline."""
        return gamma(self.predict(samples), self.baseline(samples.phase), samples.r_dot)


class LocomotionModel(_WindowedModel):
    """Body velocity from shape and shape velocity, per phase window (see module docstring).

    Learned attributes: ``limit_cycle_``, ``alpha_``, ``window_coef_`` (M, 1 + p, 3) with
    ``p = 2d + d^2`` (free) or ``d + d^2`` (kinematic, intercept row zero),
    ``coef_series_``, ``mean_series_``, ``rdot_ref_series_``.
    """

    name = "locomotion model"
    FORMS = ("kinematic", "free")

    def __init__(self, n_windows: int = 48, window_width: float = 2.0, coefficient_order: int = 16,
                 limit_cycle_order: int = 10, alphas=DEFAULT_ALPHAS, cv_folds: int = 10, cv_seed: int = 0,
                 form: str = "kinematic"):
        super().__init__(n_windows, window_width, coefficient_order, limit_cycle_order, alphas, cv_folds, cv_seed)
        self.form = form

    @property
    def _fit_intercept(self) -> bool:
        return self.form == "free"

    def _to_smoothed(self, coef: np.ndarray, theta_r: np.ndarray, theta_u: np.ndarray) -> np.ndarray:
        if self.form == "free":
            return coef
        # Kinematic form: smooth G' = G - H theta_r, the connection written as affine in r itself
        # (A(r) ~ -(G' + H r)), which stays smooth in phase where theta_r moves fast.
        d = theta_r.shape[1]
        out = coef.copy()
        H = coef[:, 1 + d:, :].reshape(len(coef), d, d, -1)  # [m, i (dr), j (r_dot), k]
        out[:, 1:1 + d, :] -= np.einsum("mi,mijk->mjk", theta_r, H)
        return out

    def _regressors(self, dr: np.ndarray, r_dot: np.ndarray, rdot_ref: np.ndarray) -> np.ndarray:
        rate = r_dot - rdot_ref if self.form == "free" else r_dot
        cross = (dr[..., :, None] * rate[..., None, :]).reshape(dr.shape[:-1] + (dr.shape[-1] * rate.shape[-1],))
        parts = [dr, rate, cross] if self.form == "free" else [rate, cross]
        return np.concatenate(parts, axis=-1)

    def _design(self, s: PhaseSamples, theta_r, theta_u, rdot_ref) -> np.ndarray:
        if self.form not in self.FORMS:
            raise ValueError(f"locomotion model form must be one of {self.FORMS}, got {self.form!r}")
        return self._regressors(s.r - theta_r, s.r_dot, rdot_ref)

    def _target(self, s: PhaseSamples) -> np.ndarray:
        return s.xi

    def fit(self, samples: PhaseSamples, limit_cycle: LimitCycle | None = None) -> "LocomotionModel":
        """Fit every window; ``limit_cycle`` defaults to one fitted on ``samples``."""
        self._fit_windows(samples, limit_cycle)
        return self

    def velocity(self, phase: np.ndarray, r: np.ndarray, r_dot: np.ndarray) -> np.ndarray:
        """Predicted body velocity (..., 3) at phases (...), shapes and shape velocities (..., d)."""
        if self.form == "free":
            theta_r, _ = self.limit_cycle_.predict(phase)
            rdot_ref = evaluate_series(self.rdot_ref_series_, phase)
            return self._apply(phase, self._regressors(r - theta_r, r_dot, rdot_ref))
        return self._apply(phase, self._regressors(r, r_dot, 0.0))

    def connection(self, phase: np.ndarray, r: np.ndarray | None = None) -> np.ndarray:
        """Estimated local connection ``A`` (..., 3, d), with ``xi = -A r_dot``.

        At shape ``r`` (..., d), by default the limit cycle ``theta_r(phase)``.
        """
        d = self.limit_cycle_.r_series_.shape[1]
        c = self.coefficients(phase)
        if self.form == "free":
            G = c[..., 1 + d:1 + 2 * d, :]  # (..., d, 3)
            return -np.swapaxes(G, -1, -2)
        if r is None:
            r = self.limit_cycle_.predict(phase)[0]
        H = c[..., 1 + d:, :].reshape(c.shape[:-2] + (d, d, c.shape[-1]))
        G = c[..., 1:1 + d, :] + np.einsum("...i,...ijk->...jk", r, H)
        return -np.swapaxes(G, -1, -2)

    def predict(self, samples: PhaseSamples, r_dot: np.ndarray | None = None) -> np.ndarray:
        """Body velocity (n, 3) from measured shape and ``r_dot`` (measured unless given)."""
        return self.velocity(samples.phase, samples.r, samples.r_dot if r_dot is None else r_dot)

    def score(self, samples: PhaseSamples, r_dot: np.ndarray | None = None) -> float:
        """``Gamma`` of the body velocity against the phase-average baseline."""
        return gamma(self.predict(samples, r_dot), self.baseline(samples.phase), samples.xi)
