"""Local linear models in phase windows, smoothed across phase (docs/design.md, section 7).

The phase circle carries ``n_windows`` equally spaced window centres
``phi_m = 2 pi m / n_windows``; window ``m`` holds the samples within
``window_width / 2`` window spacings of ``phi_m`` (``window_width > 1``
makes neighbouring windows overlap). Each window is a Taylor expansion about
a fixed point on the limit cycle, ``theta_r(phi_m)`` and ``theta_u(phi_m)``:

* actuator:   ``r_dot ~ D + E_r dr + E_u du`` with ``dr = r - theta_r(phi_m)``,
  ``du = u - theta_u(phi_m)``, optionally with ``E_u du`` replaced by a polynomial
  in the input and its rate (:mod:`analysis.model.input_terms`);
* locomotion: ``xi_k ~ C_k + B_k dr + G_k drdot + H_k : (dr outer drdot)`` with
  ``drdot = r_dot - mean_window(r_dot)``. For ``xi = -A(r) r_dot`` the
  coefficient ``G_k`` estimates ``-A_k`` at the window's limit-cycle shape, so
  :meth:`LocomotionModel.connection` returns ``-G`` in the convention of
  docs/design.md, section 6.

The locomotion model's form (which terms are fitted, how the coefficients
are smoothed and read) is a strategy object, :class:`analysis.model.forms.KinematicForm`
(the default: ``C_k = G_k rdot_bar``, ``B_k = H_k rdot_bar``, as in the
dissertation) or :class:`analysis.model.forms.FreeForm` (all terms fitted; it cannot
identify ``G`` from one low-bandwidth input, see :mod:`analysis.model.forms`).

Each window is fitted by ridge regression; one penalty per model is chosen
from ``alphas`` by ``cv_folds``-fold cross-validation in which a cycle is
never split. Every coefficient is then fitted across the window centres by a
Fourier series of order ``coefficient_order``, so the model can be queried at
any phase (the fixed point moves with it: ``theta_r(phi)``). The zeroth-order
(phase-average) baseline of the Gamma metric is the Fourier-smoothed window
mean of the target.

Every model is a scikit-learn estimator: ``__init__`` only stores its
hyperparameters, ``fit(samples)`` (a :class:`analysis.model.data.PhaseSamples`)
returns the model with learned attributes ending in ``_``, and ``score`` is a
float (Gamma), so ``get_params``, ``set_params`` and ``sklearn.base.clone``
work. The local models take the fitted :class:`LimitCycle` to expand about as
a fit argument.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator

from analysis.features.fourier import evaluate_series, fit_series
from analysis.model.data import PhaseSamples
from analysis.model.forms import KinematicForm, LocomotionForm
from analysis.model.input_terms import MAX_INPUT_ORDER, input_exponents, monomials
from analysis.model.ridge import grouped_cv_errors, ridge_path
from analysis.model.windows import (
    DEFAULT_ALPHAS,
    check_window_params,
    window_centres,
    window_members,
)

__all__ = ["LimitCycle", "ActuatorModel", "LocomotionModel", "gamma", "DEFAULT_ALPHAS"]

KINEMATIC = KinematicForm()
"""The default locomotion form."""


def gamma(pred: np.ndarray, base: np.ndarray, truth: np.ndarray) -> float:
    """``1 - sum ||pred - truth|| / sum ||base - truth||`` over rows (docs/design.md, section 7.8)."""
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

    def __init__(self, n_windows: int = 48, window_width: float = 4.0, coefficient_order: int = 23,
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
    """Shape velocity from shape and input, per phase window (eq. 4.6, optionally to higher order).

    With the defaults (``input_order=1``, ``input_rate=False``) each window fits
    ``r_dot ~ D + E_r dr + E_u du``. A higher ``input_order`` and the input rate
    replace ``E_u du`` by a polynomial in the input (and its rate); ``E_r`` stays
    independent of the input, so the model is affine in the shape with a
    phase-dependent relaxation (:mod:`analysis.model.input_terms`).

    Parameters
    ----------
    n_windows, window_width, coefficient_order, alphas, cv_folds, cv_seed
        As for every windowed model.
    input_order : int
        Total order of the input terms, ``1 .. MAX_INPUT_ORDER``.
    input_rate : bool
        Whether the input rate ``u_dot`` (K/s) is an input variable besides ``u``.

    Learned attributes: ``limit_cycle_``, ``alpha_``, ``cv_errors_``, ``input_centre_`` (degC),
    ``input_scale_`` (K), ``rate_scale_`` (K/s), ``window_coef_`` (M, 1 + d + K, d) ordered
    ``[1, dr, phi]`` (``K`` input monomials), ``coef_series_``, ``mean_series_``.

    Across phase the model smooths the absolute intercept
    ``D' = D - E_r theta_r`` rather than ``D`` (the input terms are absolute already): each
    window's fit is unchanged, but ``D`` inherits the sharp features of a near-square input's
    limit cycle, which a low-order series cannot follow, while ``D'`` is constant for a linear
    time-invariant actuator. Predictions are ``r_dot = a(phi, u, u_dot) + E_r(phi) r``.
    """

    name = "actuator model"

    def __init__(self, n_windows: int = 48, window_width: float = 4.0, coefficient_order: int = 23,
                 alphas: tuple[float, ...] = DEFAULT_ALPHAS, cv_folds: int = 10, cv_seed: int = 0,
                 input_order: int = 1, input_rate: bool = True):
        super().__init__(n_windows, window_width, coefficient_order, alphas, cv_folds, cv_seed)
        self.input_order = input_order
        self.input_rate = input_rate

    def check_params(self) -> None:
        super().check_params()
        order = self.input_order
        if isinstance(order, bool) or int(order) != order or not 1 <= order <= MAX_INPUT_ORDER:
            raise ValueError(f"{self.name}: input_order must be an integer in [1, {MAX_INPUT_ORDER}], got {order!r}")
        if not isinstance(self.input_rate, (bool, np.bool_)):
            raise ValueError(f"{self.name}: input_rate must be true or false, got {self.input_rate!r}")

    def _input_terms(self, u: np.ndarray, u_dot: np.ndarray | None) -> np.ndarray:
        """Input monomials ``phi`` (..., K) at inputs (...)."""
        if self.input_rate and u_dot is None:
            raise ValueError(f"the {self.name} has input_rate=True, so it needs the input rate u_dot (K/s); "
                             "these samples or this call carry none")
        u_s = (np.asarray(u, dtype=float) - self.input_centre_) / self.input_scale_
        v_s = None if not self.input_rate else np.asarray(u_dot, dtype=float) / self.rate_scale_
        return monomials(u_s, v_s, input_exponents(int(self.input_order), bool(self.input_rate)))

    def _design(self, s: PhaseSamples, theta_r, theta_u, rdot_ref) -> np.ndarray:
        return np.column_stack([s.r - theta_r, self._input_terms(s.u, s.u_dot)])

    def _target(self, s: PhaseSamples) -> np.ndarray:
        return s.r_dot

    def _to_smoothed(self, coef: np.ndarray, theta_r: np.ndarray, theta_u: np.ndarray) -> np.ndarray:
        d = theta_r.shape[1]
        out = coef.copy()
        out[:, 0, :] -= np.einsum("mj,mji->mi", theta_r, coef[:, 1:1 + d, :])
        return out

    def _check_samples(self, samples: PhaseSamples) -> None:
        if self.input_rate and samples.u_dot is None:
            raise ValueError(f"the {self.name} has input_rate=True, but the samples carry no input rate u_dot; "
                             "build them with PhaseSamples.from_features")

    def fit(self, samples: PhaseSamples, y=None, limit_cycle: LimitCycle | None = None) -> "ActuatorModel":
        """Fit every window about the fitted ``limit_cycle`` (default: ``LimitCycle()`` fitted on ``samples``)."""
        self.check_params()
        self._check_samples(samples)
        self.input_centre_ = float(samples.u.mean()) if samples.n else 0.0
        spread = float(samples.u.std()) if samples.n else 0.0
        self.input_scale_ = spread if spread > 0 else 1.0
        rate_spread = float(samples.u_dot.std()) if self.input_rate and samples.n else 0.0
        self.rate_scale_ = rate_spread if rate_spread > 0 else 1.0
        self._fit_windows(samples, limit_cycle)
        return self

    def affine_terms(self, phase: np.ndarray, u: np.ndarray,
                     u_dot: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``r_dot = a + E r`` at fixed phase, input and input rate: ``a`` (..., d) and ``E`` (..., d, d).

        ``u_dot`` (K/s, shape of ``u``) is needed only with ``input_rate=True``.
        """
        c = self.coefficients(phase)
        d = c.shape[-1]
        E = np.swapaxes(c[..., 1:1 + d, :], -1, -2)  # E[i, j] = d r_dot_i / d r_j
        a = c[..., 0, :] + np.einsum("...k,...ki->...i", self._input_terms(u, u_dot), c[..., 1 + d:, :])
        return a, E

    def rate(self, phase: np.ndarray, r: np.ndarray, u: np.ndarray, u_dot: np.ndarray | None = None) -> np.ndarray:
        """Predicted ``r_dot`` (..., d) at phases (...), shapes (..., d), inputs (...) and input rates (...)."""
        a, E = self.affine_terms(phase, u, u_dot)
        return a + np.einsum("...ij,...j->...i", E, r)

    def predict(self, samples: PhaseSamples) -> np.ndarray:
        """One-step ``r_dot`` predictions (n, d) from measured shape, input (and its rate) and phase."""
        return self.rate(samples.phase, samples.r, samples.u, samples.u_dot)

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
        Which terms are fitted and how they are smoothed (:mod:`analysis.model.forms`; default kinematic).

    Learned attributes: ``limit_cycle_``, ``alpha_``, ``window_coef_`` (M, 1 + p, 3) with
    ``p = 2d + d^2`` (free) or ``d + d^2`` (kinematic, intercept row zero),
    ``coef_series_``, ``mean_series_``, ``rdot_ref_series_``.
    """

    name = "locomotion model"

    def __init__(self, n_windows: int = 48, window_width: float = 4.0, coefficient_order: int = 23,
                 alphas: tuple[float, ...] = DEFAULT_ALPHAS, cv_folds: int = 10, cv_seed: int = 0,
                 form: LocomotionForm = KINEMATIC):
        super().__init__(n_windows, window_width, coefficient_order, alphas, cv_folds, cv_seed)
        self.form = form

    def check_params(self) -> None:
        super().check_params()
        if not isinstance(self.form, LocomotionForm):
            raise ValueError(f"{self.name}: form must be a LocomotionForm (analysis.model.forms.KinematicForm or "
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
        theta_r = rdot_ref = None
        if self.form.uses_reference:
            theta_r = self.limit_cycle_.predict(phase)[0]
            rdot_ref = evaluate_series(self.rdot_ref_series_, phase)
        return self._apply(phase, self.form.regressors(r, r_dot, theta_r, rdot_ref))

    def connection(self, phase: np.ndarray, r: np.ndarray | None = None) -> np.ndarray:
        """Estimated local connection ``A`` (..., 3, d), with ``xi = -A r_dot``.

        At shape ``r`` (..., d), by default the limit cycle ``theta_r(phase)``.
        """
        d = self.limit_cycle_.r_series_.shape[1]
        if r is None and self.form.connection_needs_shape:
            r = self.limit_cycle_.predict(phase)[0]
        return self.form.connection(self.coefficients(phase), r, d)

    def predict(self, samples: PhaseSamples, r_dot: np.ndarray | None = None) -> np.ndarray:
        """Body velocity (n, 3) from measured shape and ``r_dot`` (measured unless given)."""
        return self.velocity(samples.phase, samples.r, samples.r_dot if r_dot is None else r_dot)

    def score(self, samples: PhaseSamples, y=None, r_dot: np.ndarray | None = None) -> float:
        """``Gamma`` of the body velocity against the phase-average baseline."""
        return gamma(self.predict(samples, r_dot), self.baseline(samples.phase), samples.xi)
