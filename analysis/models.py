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

The locomotion model's form (which terms are fitted, how the coefficients
are smoothed and read) is a strategy object, :class:`analysis.forms.KinematicForm`
(the default: ``C_k = G_k rdot_bar``, ``B_k = H_k rdot_bar``, as in the
dissertation) or :class:`analysis.forms.FreeForm` (all terms fitted; it cannot
identify ``G`` from one low-bandwidth input, see :mod:`analysis.forms`).

Each window is fitted by ridge regression; one penalty per model is chosen
from ``alphas`` by ``cv_folds``-fold cross-validation in which a cycle is
never split. Every coefficient is then fitted across the window centres by a
Fourier series of order ``coefficient_order``, so the model can be queried at
any phase (the fixed point moves with it: ``theta_r(phi)``). The zeroth-order
(phase-average) baseline of the Gamma metric is the Fourier-smoothed window
mean of the target.

Every model is a scikit-learn estimator: ``__init__`` only stores its
hyperparameters, ``fit(samples)`` (a :class:`analysis.samples.PhaseSamples`)
returns the model with learned attributes ending in ``_``, and ``score`` is a
float (Gamma), so ``get_params``, ``set_params`` and ``sklearn.base.clone``
work. The local models take the fitted :class:`LimitCycle` to expand about as
a fit argument.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator

from analysis.forms import KinematicForm, LocomotionForm
from analysis.fourier import evaluate_series, fit_series
from analysis.ridge import grouped_cv_errors, ridge_path
from analysis.samples import PhaseSamples
from analysis.windows import DEFAULT_ALPHAS, check_window_params, window_centres, window_members

__all__ = ["LimitCycle", "ActuatorModel", "LocomotionModel", "gamma", "DEFAULT_ALPHAS"]

KINEMATIC = KinematicForm()
"""The default locomotion form."""


def gamma(pred: np.ndarray, base: np.ndarray, truth: np.ndarray) -> float:
    """``1 - sum ||pred - truth|| / sum ||base - truth||`` over rows (DESIGN section 7.8)."""
    num = np.linalg.norm(np.atleast_2d((pred - truth).T).T, axis=1).sum()
    den = np.linalg.norm(np.atleast_2d((base - truth).T).T, axis=1).sum()
    if den == 0:
        raise ValueError("the phase-average baseline is exact on these samples; Gamma is undefined")
    return float(1.0 - num / den)


class LimitCycle(BaseEstimator):
    """Phase-averaged shape and input as Fourier series of order ``order``.

    Learned attributes: ``r_series_`` (2 order + 1, d) and ``u_series_`` (2 order + 1,).
    """

    def __init__(self, order: int = 10):
        self.order = order

    def fit(self, samples: PhaseSamples, y=None) -> "LimitCycle":
        """Fit both series on ``samples`` (``y`` is unused: the targets are in the samples)."""
        if int(self.order) != self.order or self.order < 1:
            raise ValueError(f"limit-cycle order must be a positive integer, got {self.order!r}")
        self.r_series_ = fit_series(samples.phase, samples.r, self.order)
        self.u_series_ = fit_series(samples.phase, samples.u, self.order)
        return self

    def predict(self, phase: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``theta_r(phase)`` (..., d) and ``theta_u(phase)`` (...)."""
        return evaluate_series(self.r_series_, phase), evaluate_series(self.u_series_, phase)


class _WindowedModel(BaseEstimator):
    """Shared machinery: windows, grouped-CV ridge, Fourier smoothing of coefficients.

    Parameters
    ----------
    n_windows : int
        Equally spaced phase windows (>= 3).
    window_width : float
        Full window width in window spacings, in ``[1, n_windows]``.
    coefficient_order : int
        Fourier order of every coefficient across phase, in ``[0, (n_windows - 1) // 2]``.
    alphas : tuple of float
        Ridge penalties tried by grouped cross-validation.
    cv_folds : int
        Cross-validation folds (a cycle is never split).
    cv_seed : int
        Seed of the fold assignment.
    """

    def __init__(self, n_windows: int = 48, window_width: float = 2.0, coefficient_order: int = 16,
                 alphas: tuple[float, ...] = DEFAULT_ALPHAS, cv_folds: int = 10, cv_seed: int = 0):
        self.n_windows = n_windows
        self.window_width = window_width
        self.coefficient_order = coefficient_order
        self.alphas = alphas
        self.cv_folds = cv_folds
        self.cv_seed = cv_seed

    # subclasses define: _design(samples, theta_r, theta_u, rdot_ref) -> X, _target(samples) -> Y
    name = "model"
    _fit_intercept = True

    def check_params(self) -> None:
        """Raise a ValueError naming the model and the value if a hyperparameter is out of range."""
        check_window_params(self.name, self.n_windows, self.window_width, self.coefficient_order, self.alphas,
                            self.cv_folds)

    def _fit_windows(self, samples: PhaseSamples, limit_cycle: LimitCycle | None) -> None:
        self.check_params()
        self.limit_cycle_ = limit_cycle if limit_cycle is not None else LimitCycle().fit(samples)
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

    def fit(self, samples: PhaseSamples, y=None, limit_cycle: LimitCycle | None = None) -> "ActuatorModel":
        """Fit every window about the fitted ``limit_cycle`` (default: ``LimitCycle()`` fitted on ``samples``)."""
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

    def score(self, samples: PhaseSamples, y=None) -> float:
        """``Gamma`` of the shape velocity against the phase-average baseline."""
        return gamma(self.predict(samples), self.baseline(samples.phase), samples.r_dot)


class LocomotionModel(_WindowedModel):
    """Body velocity from shape and shape velocity, per phase window (see module docstring).

    Parameters
    ----------
    n_windows, window_width, coefficient_order, alphas, cv_folds, cv_seed
        As for :class:`ActuatorModel`.
    form : LocomotionForm
        Which terms are fitted and how they are smoothed (:mod:`analysis.forms`; default kinematic).

    Learned attributes: ``limit_cycle_``, ``alpha_``, ``window_coef_`` (M, 1 + p, 3) with
    ``p = 2d + d^2`` (free) or ``d + d^2`` (kinematic, intercept row zero),
    ``coef_series_``, ``mean_series_``, ``rdot_ref_series_``.
    """

    name = "locomotion model"

    def __init__(self, n_windows: int = 48, window_width: float = 2.0, coefficient_order: int = 16,
                 alphas: tuple[float, ...] = DEFAULT_ALPHAS, cv_folds: int = 10, cv_seed: int = 0,
                 form: LocomotionForm = KINEMATIC):
        super().__init__(n_windows, window_width, coefficient_order, alphas, cv_folds, cv_seed)
        self.form = form

    def check_params(self) -> None:
        super().check_params()
        if not isinstance(self.form, LocomotionForm):
            raise ValueError(f"{self.name}: form must be a LocomotionForm (analysis.forms.KinematicForm or "
                             f"FreeForm), got {self.form!r}")

    @property
    def _fit_intercept(self) -> bool:
        return self.form.fit_intercept

    def _to_smoothed(self, coef: np.ndarray, theta_r: np.ndarray, theta_u: np.ndarray) -> np.ndarray:
        return self.form.to_smoothed(coef, theta_r)

    def _design(self, s: PhaseSamples, theta_r, theta_u, rdot_ref) -> np.ndarray:
        return self.form.design(s.r - theta_r, s.r_dot, rdot_ref)

    def _target(self, s: PhaseSamples) -> np.ndarray:
        return s.xi

    def fit(self, samples: PhaseSamples, y=None, limit_cycle: LimitCycle | None = None) -> "LocomotionModel":
        """Fit every window about the fitted ``limit_cycle`` (default: ``LimitCycle()`` fitted on ``samples``)."""
        self._fit_windows(samples, limit_cycle)
        return self

    def velocity(self, phase: np.ndarray, r: np.ndarray, r_dot: np.ndarray) -> np.ndarray:
        """Predicted body velocity (..., 3) at phases (...), shapes and shape velocities (..., d)."""
        return self._apply(phase, self.form.regressors(self, phase, r, r_dot))

    def connection(self, phase: np.ndarray, r: np.ndarray | None = None) -> np.ndarray:
        """Estimated local connection ``A`` (..., 3, d), with ``xi = -A r_dot``.

        At shape ``r`` (..., d), by default the limit cycle ``theta_r(phase)``.
        """
        d = self.limit_cycle_.r_series_.shape[1]
        return self.form.connection(self, self.coefficients(phase), phase, r, d)

    def predict(self, samples: PhaseSamples, r_dot: np.ndarray | None = None) -> np.ndarray:
        """Body velocity (n, 3) from measured shape and ``r_dot`` (measured unless given)."""
        return self.velocity(samples.phase, samples.r, samples.r_dot if r_dot is None else r_dot)

    def score(self, samples: PhaseSamples, y=None, r_dot: np.ndarray | None = None) -> float:
        """``Gamma`` of the body velocity against the phase-average baseline."""
        return gamma(self.predict(samples, r_dot), self.baseline(samples.phase), samples.xi)
