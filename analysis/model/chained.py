"""Chained prediction: temperature cycle -> shape -> body velocity -> pose (docs/design.md, section 7.7).

The prediction runs on a phase-locked grid: each half-cycle gets
``steps_per_cycle / 2`` equal steps, so every candidate in a batch has the
same number of steps whatever its cycle times, and cycle boundaries fall
exactly on grid nodes. The shape starts on the limit cycle at phase 0 (the
input's phase at the start). The actuator model is affine in the shape at a
given phase and input, ``r_dot = a(t) + E(t) r``, so each classical RK4 step
is an affine map ``r_{n+1} = Phi_n r_n + psi_n`` whose ``Phi`` and ``psi`` are
computed for all steps and candidates at once; only the cheap recurrence
runs in a loop. The body velocity follows from the locomotion model at every
node, and the pose is chained on SE(2) with the exponential of the
trapezoidal mean twist of each step.

:class:`ChainedModel` composes its parts as objects (as PySINDy composes its
differentiation, library and optimiser): a :class:`~analysis.model.local.LimitCycle`,
an :class:`~analysis.model.local.ActuatorModel` and a
:class:`~analysis.model.local.LocomotionModel`, each with its own hyperparameters.
:func:`chained_model_from_config` builds it from the config's ``model``
section, the one place the config's hyperparameters are mapped onto estimators.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sklearn.base import BaseEstimator, clone

from analysis.cycle.waveforms import parameterisation_of, to_six
from analysis.model.adaptive import AdaptiveActuatorModel, AdaptiveLocomotionModel
from analysis.model.data import PhaseSamples, nominal_rate_series
from analysis.model.forms import form_named
from analysis.model.local import ActuatorModel, LimitCycle, LocomotionModel, gamma
from fea.core import se2
from fea.core.schedule import Schedule

__all__ = ["predicted_nominal", "rebase_chained", "ChainedModel", "ChainedPrediction", "chained_model_from_config", "input_rate", "phase_grid"]

_HOUR = 3600.0


def phase_grid(params: np.ndarray, parameterisation: str, initial_temperature_C,
               points_per_half: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times, phases and inputs on a phase-locked grid.

    Parameters
    ----------
    params : ndarray, shape (B, k, p)
        ``k`` consecutive cycles for each of ``B`` candidates.
    parameterisation : {"six", "symmetric"}
    initial_temperature_C : float or ndarray, shape (B,)
    points_per_half : int
        Grid intervals per half-cycle.

    Returns
    -------
    time_s, phase, u : ndarray, shape (B, 2 k points_per_half + 1)
        The last node is the end of the last cycle (phase 0 of a next cycle).
    """
    params = np.asarray(params, dtype=float)
    B, k, p = params.shape
    six = to_six(params.reshape(B * k, p), parameterisation).reshape(B, k, 6)
    T_low, t_cool, eta_c, T_high, t_heat, eta_h = np.moveaxis(six, -1, 0)  # each (B, k)
    T_prev = np.concatenate([np.broadcast_to(np.asarray(initial_temperature_C, float), (B,))[:, None],
                             T_high[:, :-1]], axis=1)
    f = np.arange(points_per_half) / points_per_half  # (n,)
    start = np.concatenate([np.zeros((B, 1)), np.cumsum(t_cool + t_heat, axis=1)[:, :-1]], axis=1) * _HOUR
    ramp_c = np.minimum(f / eta_c[..., None], 1.0)
    ramp_h = np.minimum(f / eta_h[..., None], 1.0)
    t_c = start[..., None] + f * t_cool[..., None] * _HOUR
    t_h = start[..., None] + (t_cool[..., None] + f * t_heat[..., None]) * _HOUR
    u_c = T_prev[..., None] + (T_low - T_prev)[..., None] * ramp_c
    u_h = T_low[..., None] + (T_high - T_low)[..., None] * ramp_h
    time_s = np.concatenate([t_c, t_h], axis=-1).reshape(B, -1)
    u = np.concatenate([u_c, u_h], axis=-1).reshape(B, -1)
    phase = np.tile(np.concatenate([np.pi * f, np.pi + np.pi * f]), (B, k))
    end = (start[:, -1] + (t_cool[:, -1] + t_heat[:, -1]) * _HOUR)[:, None]
    return (np.concatenate([time_s, end], axis=1), np.concatenate([phase, np.zeros((B, 1))], axis=1),
            np.concatenate([u, T_high[:, -1:]], axis=1))


def input_rate(time_s: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Input rate on a grid, K/s: central differences (one-sided at the ends), shape of ``u`` (B, n).

    On the piecewise-linear schedule this is the exact ramp rate except at the two nodes around a
    ramp's end, which get the mean rate over their two intervals (the features' rate is low-passed
    there too).
    """
    rate = np.empty_like(u)
    rate[:, 1:-1] = (u[:, 2:] - u[:, :-2]) / (time_s[:, 2:] - time_s[:, :-2])
    rate[:, 0] = (u[:, 1] - u[:, 0]) / (time_s[:, 1] - time_s[:, 0])
    rate[:, -1] = (u[:, -1] - u[:, -2]) / (time_s[:, -1] - time_s[:, -2])
    return rate


@dataclass(frozen=True)
class ChainedPrediction:
    """Free-running prediction for a batch of ``B`` candidates on ``N + 1`` nodes.

    Attributes
    ----------
    time_s, phase, u : ndarray, shape (B, N + 1)
    r, r_dot : ndarray, shape (B, N + 1, d)
    xi, pose : ndarray, shape (B, N + 1, 3)
    cycle_motion : ndarray, shape (B, k, 3)
        ``g(start)^-1 g(end)`` of each cycle.
    dx_percent : ndarray, shape (B,)
        Mean forward displacement per cycle over the cycles after the first, % of body length.
    """
    time_s: np.ndarray
    phase: np.ndarray
    u: np.ndarray
    r: np.ndarray
    r_dot: np.ndarray
    xi: np.ndarray
    pose: np.ndarray
    cycle_motion: np.ndarray
    dx_percent: np.ndarray
    cycle_dx_percent: np.ndarray


class ChainedModel(BaseEstimator):
    """Actuator and locomotion models in series (see :mod:`analysis.model.local`).

    Parameters
    ----------
    limit_cycle : LimitCycle, optional
        The phase-averaged orbit both local models expand about (default ``LimitCycle()``).
    actuator : ActuatorModel, optional
        Shape velocity from shape and input (default ``ActuatorModel()``).
    locomotion : LocomotionModel, optional
        Body velocity from shape and shape velocity (default ``LocomotionModel()``).
    steps_per_cycle : int
        Even number of RK4 steps per cycle of the chained prediction.

    The parts are templates: :meth:`fit` fits clones of them. Learned attributes:
    ``limit_cycle_``, ``actuator_``, ``locomotion_`` (the fitted clones) and ``body_length_m_``.
    Nested hyperparameters follow scikit-learn's ``part__name`` convention, e.g.
    ``set_params(actuator__n_windows=24)``.
    """
    def __init__(self, limit_cycle: LimitCycle | None = None, actuator: ActuatorModel | None = None,
                 locomotion: LocomotionModel | None = None, steps_per_cycle: int = 120):
        self.limit_cycle = limit_cycle
        self.actuator = actuator
        self.locomotion = locomotion
        self.steps_per_cycle = steps_per_cycle

    def _parts(self) -> tuple[LimitCycle, ActuatorModel, LocomotionModel]:
        """Unfitted copies of the three parts (defaults for those not given)."""
        return (clone(self.limit_cycle) if self.limit_cycle is not None else LimitCycle(),
                clone(self.actuator) if self.actuator is not None else ActuatorModel(),
                clone(self.locomotion) if self.locomotion is not None else LocomotionModel())

    def check_params(self) -> None:
        """Raise a ValueError naming the part and the value if a hyperparameter is out of range."""
        if int(self.steps_per_cycle) != self.steps_per_cycle or self.steps_per_cycle < 4 or self.steps_per_cycle % 2:
            raise ValueError(f"steps_per_cycle must be an even integer >= 4, got {self.steps_per_cycle!r}")
        _, actuator, locomotion = self._parts()
        actuator.check_params()
        locomotion.check_params()

    def fit(self, samples: PhaseSamples, y=None) -> "ChainedModel":
        """Fit the limit cycle, then both local models about it, on the training samples.

        Parameters
        ----------
        samples : PhaseSamples
            Training samples (targets included; ``y`` is unused). Their ``body_length_m``
            sets the unit of the predicted displacement.
        """
        self.check_params()
        limit_cycle, actuator, locomotion = self._parts()
        self.limit_cycle_ = limit_cycle.fit(samples)
        self.actuator_ = actuator.fit(samples, limit_cycle=self.limit_cycle_)
        self.locomotion_ = locomotion.fit(samples, limit_cycle=self.limit_cycle_)
        self.body_length_m_ = float(samples.body_length_m)
        return self

    def partial_fit(self, samples: PhaseSamples, y=None) -> "ChainedModel":
        """Continue the stream of adaptive parts (:mod:`analysis.model.adaptive`); fit if unfitted.

        The limit cycle stays (move it with :func:`rebase_chained`).

        Raises
        ------
        ValueError
            If a local model is a batch model, which is refitted rather than updated.
        """
        if not hasattr(self, "limit_cycle_"):
            return self.fit(samples)
        for part in (self.actuator_, self.locomotion_):
            if not hasattr(part, "partial_fit"):
                raise ValueError(f"the {part.name} is a batch model: it is refitted (fit), not updated "
                                 f"(partial_fit); use model.estimator: rls for an adaptive model")
            part.partial_fit(samples)
        return self

    def predict_rates(self, samples: PhaseSamples) -> tuple[np.ndarray, np.ndarray]:
        """One-step chained predictions from measured shape, input and phase.

        Returns
        -------
        r_dot : ndarray, shape (n, d)
            From the actuator model.
        xi : ndarray, shape (n, 3)
            From the locomotion model driven by the *predicted* ``r_dot``.
        """
        r_dot = self.actuator_.predict(samples)
        return r_dot, self.locomotion_.predict(samples, r_dot)

    def predict(self, samples: PhaseSamples) -> np.ndarray:
        """One-step chained body velocity (n, 3): the locomotion model driven by the predicted ``r_dot``."""
        return self.predict_rates(samples)[1]

    def score(self, samples: PhaseSamples, y=None) -> float:
        """Gamma of the chained one-step body velocity (:func:`analysis.model.metrics.one_step_gammas` has all three)."""
        return gamma(self.predict(samples), self.locomotion_.baseline(samples.phase), samples.xi)

    def simulate(self, params, parameterisation: str, initial_temperature_C=50.0) -> ChainedPrediction:
        """Free-running prediction of consecutive cycles.

        Parameters
        ----------
        params : array_like, shape (B, k, p) or (k, p)
            Cycle parameters of each candidate (a 2-D array is one candidate).
        parameterisation : {"six", "symmetric"}
        initial_temperature_C : float or array_like, shape (B,)
        """
        params = np.asarray(params, dtype=float)
        if params.ndim == 2:
            params = params[None]
        if params.ndim != 3:
            raise ValueError(f"params must have shape (B, k, p) or (k, p), got {params.shape}")
        half = self.steps_per_cycle // 2
        t, phase, u = phase_grid(params, parameterisation, initial_temperature_C, 2 * half)
        a, E = self.actuator_.affine_terms(phase, u, input_rate(t, u))  # fine grid: coarse nodes are the even ones
        h = (t[:, 2::2] - t[:, :-2:2])[..., None, None]  # (B, N, 1, 1)
        E1, E2, E3 = E[:, :-2:2], E[:, 1::2], E[:, 2::2]
        c1, c2, c3 = a[:, :-2:2, :, None], a[:, 1::2, :, None], a[:, 2::2, :, None]
        eye = np.eye(E.shape[-1])
        K1, C1 = E1, c1
        K2, C2 = E2 + 0.5 * h * E2 @ K1, c2 + 0.5 * h * E2 @ C1
        K3, C3 = E2 + 0.5 * h * E2 @ K2, c2 + 0.5 * h * E2 @ C2
        K4, C4 = E3 + h * E3 @ K3, c3 + h * E3 @ C3
        Phi = eye + h / 6 * (K1 + 2 * K2 + 2 * K3 + K4)
        psi = (h / 6 * (C1 + 2 * C2 + 2 * C3 + C4))[..., 0]
        B, N = psi.shape[:2]
        r = np.empty((B, N + 1, E.shape[-1]))
        theta_r0, _ = self.limit_cycle_.predict(np.zeros(B))
        r[:, 0] = theta_r0
        for n in range(N):
            r[:, n + 1] = np.einsum("bij,bj->bi", Phi[:, n], r[:, n]) + psi[:, n]
        tc, pc, uc = t[:, ::2], phase[:, ::2], u[:, ::2]
        ac, Ec = a[:, ::2], E[:, ::2]
        r_dot = ac + np.einsum("bnij,bnj->bni", Ec, r)
        xi = self.locomotion_.velocity(pc, r, r_dot)
        steps = np.diff(tc, axis=1)[..., None] * 0.5 * (xi[:, 1:] + xi[:, :-1])
        pose = se2.accumulate(np.zeros(3), se2.exp(steps))
        k = params.shape[1]
        starts = pose[:, ::self.steps_per_cycle]  # (B, k + 1, 3)
        motion = se2.relative(starts[:, :-1], starts[:, 1:])
        cycle_dx = 100.0 * motion[..., 0] / self.body_length_m_
        mean_dx = cycle_dx[:, 1:].mean(1) if k > 1 else cycle_dx[:, 0]
        return ChainedPrediction(tc, pc, uc, r, r_dot, xi, pose, motion, mean_dx, cycle_dx)

    def predict_schedule(self, schedule: Schedule) -> ChainedPrediction:
        """Free-running prediction of a schedule built from cycle parameters (its metadata)."""
        if schedule.cycle_params.shape[0] == 0:
            raise ValueError("the schedule carries no cycle parameters; build it with analysis.cycle.waveforms")
        return self.simulate(schedule.cycle_params, parameterisation_of(schedule.param_names),
                             float(schedule.temperature_C[0]))


def chained_model_from_config(model: dict, input_order: int | None = None) -> ChainedModel:
    """The chained model of a config's ``model`` section (validated; ``phase_bins`` is the metrics').

    ``input_order`` overrides ``actuator_input_order``; it is needed when the config lists candidate
    orders (chosen per iteration by :class:`analysis.model.order_selection.InputOrderSearch` in
    :func:`analysis.pipeline.steps.fit.fit_iteration`).

    ``estimator: batch``: both local models get the section's window, smoothing and ridge settings;
    the actuator its ``actuator_input_order`` and ``actuator_input_rate``, the locomotion model the form
    :func:`analysis.model.forms.form_named` of ``locomotion_form``.
    ``estimator: rls``: the adaptive models of :mod:`analysis.model.adaptive` with the window and smoothing
    settings and ``lambda_rls``, ``lambda_gamma``, ``initial_covariance``, ``rls_samples_per_cycle`` (as
    ``samples_per_cycle``; the ridge settings and the
    form are the batch model's only).
    """
    windows = {"n_windows": model["n_windows"], "window_width": model["window_width"],
               "coefficient_order": model["coefficient_order"]}
    estimator = model["estimator"]
    if estimator == "rls":
        rls = {**windows, "lambda_rls": model["lambda_rls"], "lambda_gamma": model["lambda_gamma"],
               "initial_covariance": model["initial_covariance"],
               "samples_per_cycle": model["rls_samples_per_cycle"]}
        actuator, locomotion = AdaptiveActuatorModel(**rls), AdaptiveLocomotionModel(**rls)
    elif estimator == "batch":
        local = {**windows, "alphas": tuple(model["alphas"]), "cv_folds": model["cv_folds"]}
        order = model["actuator_input_order"] if input_order is None else input_order
        if isinstance(order, (list, tuple)):
            raise ValueError(f"model.actuator_input_order = {order!r} lists candidate orders: they are chosen by "
                             "cross-validation in analysis.pipeline.steps.fit.fit_iteration; pass input_order= to build one")
        actuator = ActuatorModel(**local, input_order=order,
                                 input_rate=model["actuator_input_rate"])
        locomotion = LocomotionModel(**local, form=form_named(model["locomotion_form"]))
    else:
        raise ValueError(f"model.estimator must be 'batch' or 'rls', got {estimator!r}")
    return ChainedModel(limit_cycle=LimitCycle(model["limit_cycle_order"]), actuator=actuator, locomotion=locomotion,
                        steps_per_cycle=model["steps_per_cycle"])


def predicted_nominal(model, params: np.ndarray, parameterisation: str, initial_temperature_C: float,
                      cycles: int = 4) -> tuple[LimitCycle, np.ndarray]:
    """The nominal gait of a new cycle as the fitted chained ``model`` predicts it (no simulation).

    The model runs ``cycles`` repeats of ``params`` (p,) from ``initial_temperature_C``; the last cycle's
    predicted shape, input and shape rate on the phase-locked grid give a :class:`LimitCycle` (the
    model's limit-cycle order) and :func:`nominal_rate_series`.

    Returns
    -------
    limit_cycle : LimitCycle
    rdot_series : ndarray, shape (2K + 1, d)
    """
    pred = model.simulate(np.tile(np.asarray(params, dtype=float), (cycles, 1)), parameterisation,
                          initial_temperature_C)
    n = model.steps_per_cycle
    last = slice(len(pred.phase[0]) - 1 - n, len(pred.phase[0]) - 1)
    s = PhaseSamples(pred.phase[0, last], pred.r[0, last], pred.r_dot[0, last], pred.u[0, last], pred.xi[0, last],
                     np.zeros(n, dtype=np.int64), model.body_length_m_)
    order = model.limit_cycle_.order
    return LimitCycle(order).fit(s), nominal_rate_series(s, order)


def rebase_chained(model, params: np.ndarray, parameterisation: str, initial_temperature_C: float,
                   order: str = "zeroth") -> None:
    """Rebase both adaptive parts of a chained ``model`` onto the predicted nominal gait of ``params``.

    ``order`` as for :meth:`_RLSWindows.rebase` (``"zeroth"``: eq. 2.8).
    """
    limit_cycle, rdot_series = predicted_nominal(model, params, parameterisation, initial_temperature_C)
    model.actuator_.rebase(limit_cycle, rdot_series, order)
    model.locomotion_.rebase(limit_cycle, rdot_series, order)
    model.limit_cycle_ = limit_cycle
