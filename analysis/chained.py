"""Chained prediction: temperature cycle -> shape -> body velocity -> pose (DESIGN section 7.7).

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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sklearn.base import BaseEstimator

from analysis.models import DEFAULT_ALPHAS, ActuatorModel, LimitCycle, LocomotionModel, gamma
from analysis.samples import PhaseSamples
from analysis.waveforms import parameterisation_of, to_six
from fea.core import se2
from fea.core.schedule import Schedule

__all__ = ["ChainedModel", "ChainedPrediction", "phase_grid"]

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
    """Actuator and locomotion models in series (see :mod:`analysis.models`).

    Parameters
    ----------
    n_windows, window_width, coefficient_order, limit_cycle_order, alphas, cv_folds, cv_seed
        Shared by both local models (see :class:`analysis.models.ActuatorModel`).
    locomotion_form : {"kinematic", "free"}
        See :class:`analysis.models.LocomotionModel`.
    steps_per_cycle : int
        Even number of RK4 steps per cycle of the chained prediction.

    Learned attributes: ``limit_cycle_``, ``actuator_``, ``locomotion_``, ``body_length_m_``.
    """

    def __init__(self, n_windows: int = 48, window_width: float = 2.0, coefficient_order: int = 16,
                 limit_cycle_order: int = 10, alphas=DEFAULT_ALPHAS, cv_folds: int = 10, cv_seed: int = 0,
                 locomotion_form: str = "kinematic", steps_per_cycle: int = 120):
        self.n_windows = n_windows
        self.window_width = window_width
        self.coefficient_order = coefficient_order
        self.limit_cycle_order = limit_cycle_order
        self.alphas = alphas
        self.cv_folds = cv_folds
        self.cv_seed = cv_seed
        self.locomotion_form = locomotion_form
        self.steps_per_cycle = steps_per_cycle

    def _local_params(self) -> dict:
        return dict(n_windows=self.n_windows, window_width=self.window_width,
                    coefficient_order=self.coefficient_order, limit_cycle_order=self.limit_cycle_order,
                    alphas=self.alphas, cv_folds=self.cv_folds, cv_seed=self.cv_seed)

    def fit(self, samples: PhaseSamples, body_length_m: float = 1.0) -> "ChainedModel":
        """Fit the limit cycle and both local models on the training samples."""
        if int(self.steps_per_cycle) != self.steps_per_cycle or self.steps_per_cycle < 4 or self.steps_per_cycle % 2:
            raise ValueError(f"steps_per_cycle must be an even integer >= 4, got {self.steps_per_cycle!r}")
        if not body_length_m > 0:
            raise ValueError(f"body_length_m must be positive, got {body_length_m!r}")
        self.limit_cycle_ = LimitCycle(self.limit_cycle_order).fit(samples)
        self.actuator_ = ActuatorModel(**self._local_params()).fit(samples, self.limit_cycle_)
        self.locomotion_ = LocomotionModel(**self._local_params(), form=self.locomotion_form).fit(
            samples, self.limit_cycle_)
        self.body_length_m_ = float(body_length_m)
        return self

    def predict(self, samples: PhaseSamples) -> tuple[np.ndarray, np.ndarray]:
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

    def score(self, samples: PhaseSamples) -> dict:
        """One-step Gammas: shape velocity, chained body velocity, and body velocity from measured ``r_dot``."""
        r_dot, xi = self.predict(samples)
        return {
            "gamma_r_dot": gamma(r_dot, self.actuator_.baseline(samples.phase), samples.r_dot),
            "gamma_xi": gamma(xi, self.locomotion_.baseline(samples.phase), samples.xi),
            "gamma_xi_measured_r_dot": self.locomotion_.score(samples),
        }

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
        a, E = self.actuator_.affine_terms(phase, u)  # fine grid: coarse nodes are the even ones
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
            raise ValueError("the schedule carries no cycle parameters; build it with analysis.waveforms")
        return self.simulate(schedule.cycle_params, parameterisation_of(schedule.param_names),
                             float(schedule.temperature_C[0]))
