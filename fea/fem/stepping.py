"""Error-controlled adaptive backward-Euler time stepping driven by a temperature schedule.

Each step solves the coupled problem at the step's end temperature
(:func:`fea.fem.newton.solve_step`). Newton starts from the quadratic
extrapolation of the last three accepted states (the linear one after the
first step of a segment): on the nominal bilayer cycle this cut the Newton
iterations from 594 to 401 and the factorisations from 439 to 247, with the
same answers to 0.06 %. The error estimate uses the linear predictor.

Step control
------------
* **Local error.** With the predictor ``U_p = U_n + (dt / dt_prev) (U_n - U_{n-1})``
  and the backward-Euler solution ``U_c``, the local truncation error of the
  step is estimated as ``e = dt / (dt + dt_prev) (U_c - U_p)`` (both differ
  from the exact solution by terms in ``U''``; the predictor's error is
  ``(dt + dt_prev) / dt`` times the corrector's). The step is accepted when
  ``max |e_i| / (rtol * scale_i) <= 1``, with ``scale`` from the caller (a
  length for displacements, a chemical potential for ``mu``). The next step is
  ``dt * clip(safety * err^(-1/2), 1 / max_growth ... max_growth)``; a rejected
  step is retried at ``dt * max(0.2, safety * err^(-1/2))``.
* **Kinks.** A breakpoint of the schedule is a kink of ``T(t)`` and hence of
  ``U(t)``. Steps land on every breakpoint, and the first step after one has no
  error estimate across the kink: it takes at most a quarter of the last step,
  starts Newton from the last step's rate (the solvent and the network's
  viscous stress do not kink with the bath; a zeroth-order start sets the
  viscous stress to zero, which Newton could not undo at any step after the
  crawler's fastest heating ramp), and is accepted on its Newton convergence
  alone; the error control takes over from the next step.
* **Temperature cap.** The bath may change by at most ``max_dT_K`` per step,
  which keeps Newton's starting point close on steep ramps.
* **Failures.** A Newton failure cuts the step by ``4`` and retries. At
  ``min_dt_s`` a solve that started from a predictor is retried once from the
  last state with full Newton (a predictor can lead Newton into a basin it
  cannot leave); only a failure of that raises :class:`ConvergenceError`, with
  the time, the temperature, the step and the residual history.
* **Output.** The observer is called on the output grid with the state
  interpolated linearly between the accepted steps around each output time
  (consistent with the first-order scheme); outputs never force a step.
* **Checkpoints.** At the breakpoints listed as checkpoint times (the
  starts of cycles) the integrator hands its whole state to a callback and
  forgets its LU factorisation, so a run resumed from that state takes the
  same steps and Newton iterations, to the last bit, as one that never
  stopped (Newton's chord iterations would otherwise start from a different
  factorisation).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from fea.core.errors import ConvergenceError
from fea.core.schedule import Schedule
from fea.fem.assembly import Discretisation
from fea.fem.newton import NewtonCache, solve_step

__all__ = ["StepControl", "IntegrationResult", "integrate", "C_TO_K"]

C_TO_K = 273.15
log = logging.getLogger(__name__)


@dataclass(frozen=True)
class StepControl:
    """Step-size control (s, K, dimensionless)."""

    initial_dt_s: float = 60.0
    min_dt_s: float = 1e-3
    max_dt_s: float = 1800.0
    max_dT_K: float = 1.0
    rtol: float = 1e-3
    max_growth: float = 2.0
    safety: float = 0.9
    #: the column order of Newton's factorisations (:class:`fea.fem.newton.NewtonCache`)
    lu_ordering: str = "COLAMD"


@dataclass(frozen=True)
class IntegrationResult:
    """What :func:`integrate` returns (a failure raises :class:`ConvergenceError` instead).

    Attributes
    ----------
    observations : list
        ``observe(U, T_K)`` at every output time.
    steps, newton_iterations, factorisations : int
        Accepted steps, Newton iterations and LU factorisations.
    rejected_error, rejected_newton : int
        Steps retried for a too large error estimate and for a Newton failure.
    smallest_step_s, wall_time_s : float
    success : bool
        Always True for a returned result.
    message : str
    """

    observations: list
    steps: int
    newton_iterations: int
    factorisations: int
    rejected_error: int
    rejected_newton: int
    smallest_step_s: float
    wall_time_s: float
    success: bool = True
    message: str = "reached the end of the schedule"

    def stats(self) -> dict:
        """The counts and times as a plain dict (for a record's ``solver_stats``)."""
        keys = ("steps", "newton_iterations", "factorisations", "rejected_error", "rejected_newton",
                "smallest_step_s", "wall_time_s")
        return {k: getattr(self, k) for k in keys}


def _step_limit(schedule: Schedule, t: float, control: StepControl) -> float:
    """Longest step from ``t`` allowed by the temperature cap on the current segment."""
    seg = min(int(np.searchsorted(schedule.time_s, t, side="right")) - 1, len(schedule.time_s) - 2)
    slope = abs(schedule.temperature_C[seg + 1] - schedule.temperature_C[seg]) / (
        schedule.time_s[seg + 1] - schedule.time_s[seg])
    return control.max_dT_K / slope if slope > 0 else np.inf


def integrate(disc: Discretisation, schedule: Schedule, U0: np.ndarray, fixed: np.ndarray,
              output_times: np.ndarray, observe: Callable[[np.ndarray, float], object],
              control: StepControl, error_scale: np.ndarray,
              body_force: np.ndarray | None = None, kernels: tuple = (),
              on_step: Callable[[np.ndarray, np.ndarray, float, float], None] | None = None,
              checkpoint_times: np.ndarray = (), on_checkpoint: Callable[[dict], None] | None = None,
              resume: dict | None = None) -> IntegrationResult:
    """March from the first breakpoint to the last with error-controlled steps.

    Parameters
    ----------
    disc : Discretisation
    schedule : Schedule
    U0 : ndarray, shape (n_dof,)
        State at ``schedule.time_s[0]`` (prescribed values included).
    fixed : ndarray of int
        Prescribed dofs (their values stay those of ``U0``).
    output_times : ndarray, shape (m,)
        Increasing times inside the schedule, s; ``observe(U, T_K)`` is called at each.
    control : StepControl
    error_scale : ndarray, shape (n_dof,)
        Size of each unknown against which ``rtol`` is applied (m for
        displacements, J/mol for ``mu``).
    body_force : ndarray, shape (2,), optional
        Dead load per reference volume, N/m^3.
    kernels : tuple of FormKernel
        Extra residual terms (contact), passed to every Newton solve.
    on_step : callable, optional
        ``on_step(U, U_prev, dt_s, t_s)`` after every accepted step (diagnostics
        that need a real step, not an interpolated state: contact forces).
    checkpoint_times : array_like
        Breakpoints of the schedule at which ``on_checkpoint(state)`` is called
        (other times are ignored).
    on_checkpoint : callable, optional
        Receives the integrator's state (a dict of arrays, numbers and the
        observations so far) to save.
    resume : dict, optional
        A state given to ``on_checkpoint`` by an earlier run of the same
        problem: integration continues from it (``U0`` is then ignored).

    Returns
    -------
    IntegrationResult

    Raises
    ------
    ConvergenceError
        If Newton fails at the minimum step; its ``state`` attribute holds the
        last accepted state, its time (s) and the temperature that failed (K).
    """
    start = time.perf_counter()
    output_times = np.asarray(output_times, dtype=float)
    t = float(schedule.time_s[0])
    U = U0.copy()
    weight = 1.0 / (control.rtol * np.asarray(error_scale, dtype=float))
    free = np.setdiff1d(np.arange(len(U0)), fixed)
    observations: list = []
    out_index = 0
    checkpoint_times = np.asarray(checkpoint_times, dtype=float)

    def emit(U_a: np.ndarray, t_a: float, U_b: np.ndarray, t_b: float) -> None:
        nonlocal out_index
        while out_index < len(output_times) and output_times[out_index] <= t_b + 1e-9 * max(1.0, abs(t_b)):
            t_o = output_times[out_index]
            w = 1.0 if t_b == t_a else min(1.0, max(0.0, (t_o - t_a) / (t_b - t_a)))
            T_o = float(schedule.temperature_at([t_o])[0]) + C_TO_K
            observations.append(observe(U_a + w * (U_b - U_a), T_o))
            out_index += 1

    stats = {"steps": 0, "newton_iterations": 0, "factorisations": 0, "rejected_error": 0,
             "rejected_newton": 0, "smallest_step_s": np.inf}
    dt = control.initial_dt_s
    if resume is None:
        emit(U, t, U, t)
    else:
        U, t, dt = resume["U"].copy(), float(resume["t_s"]), float(resume["dt_s"])
        observations, out_index = list(resume["observations"]), int(resume["out_index"])
        stats.update(resume["stats"])
    factorisations_before = stats["factorisations"]
    cache = NewtonCache(control.lu_ordering)
    U_last, dt_last = None, None  # previous accepted state and step (None right after a breakpoint)
    # the state before the last breakpoint: the first step after a kink starts Newton from its rate (the
    # solvent and the network's viscous stress do not kink with the bath), but has no error estimate
    U_kink = None if resume is None else resume.get("U_before")
    if resume is not None:
        dt_last = resume["dt_last_s"]
    U_older, dt_older = None, None  # the one before (quadratic start for Newton)
    for target in schedule.time_s[1:]:
        target = float(target)
        if target <= t:  # before the resumed state
            continue
        while t < target - 1e-9 * max(1.0, abs(target)):
            step = min(dt, control.max_dt_s, _step_limit(schedule, t, control))
            if U_last is None and dt_last is not None:
                step = min(step, 0.25 * dt_last)
            remaining = target - t
            if remaining <= 1.25 * step:
                step = remaining
            elif remaining < 2.0 * step:
                step = 0.5 * remaining
            from_last = False  # Newton from the last state instead of the predictor (the last resort)
            while True:
                T_end = float(schedule.temperature_at([t + step])[0]) + C_TO_K
                guess = U.copy()
                if U_last is None and U_kink is not None and not from_last:
                    guess[free] += (step / dt_last) * (U[free] - U_kink[free])
                if U_last is not None:
                    linear = U[free] + (step / dt_last) * (U[free] - U_last[free])
                    if not from_last:
                        guess[free] = linear
                    if U_older is not None and not from_last:  # quadratic through the last three states
                        d1 = (U[free] - U_last[free]) / dt_last
                        d0 = (U_last[free] - U_older[free]) / dt_older
                        guess[free] += step * (step + dt_last) * (d1 - d0) / (dt_last + dt_older)
                try:
                    # the retry is full Newton: a factorisation from the failed start would mislead it again
                    res = solve_step(disc, guess, U, T_end, step, fixed, body_force,
                                     cache=None if from_last else cache, kernels=kernels,
                                     ordering=control.lu_ordering)
                    if from_last:
                        factorisations_before += res.factorisations
                except ConvergenceError as exc:
                    stats["rejected_newton"] += 1
                    at_minimum = step <= control.min_dt_s * (1 + 1e-12)
                    if at_minimum and not from_last and np.any(guess[free] != U[free]):
                        # a predictor can lead Newton into a basin it cannot leave (a body tipping over a
                        # contact point); from the last state it may converge
                        log.debug("Newton failed at the minimum step at t = %g s; retrying from the last state", t)
                        from_last = True
                        continue
                    if at_minimum:
                        error = ConvergenceError(f"step failed at the minimum step {step:g} s from t = {t:g} s "
                                                 f"(T = {T_end - C_TO_K:.3f} C): {exc}")
                        error.state = (U.copy(), t, T_end)  # the last accepted state, for diagnostics
                        raise error from None
                    log.debug("Newton failed at t = %g s, dt = %g s; cutting the step", t, step)
                    step = max(0.25 * step, control.min_dt_s)
                    continue
                stats["newton_iterations"] += res.iterations
                if U_last is None:
                    err = 0.0  # no history across a kink or at the start
                else:
                    estimate = step / (step + dt_last) * (res.U[free] - linear)
                    err = float(np.abs(estimate * weight[free]).max())
                if err <= 1.0:
                    break
                stats["rejected_error"] += 1
                new = step * max(0.2, control.safety * err ** -0.5)
                if step <= control.min_dt_s * (1 + 1e-12):
                    break  # accept: the error cannot be reduced further
                step = max(new, control.min_dt_s)
            U_older, dt_older = (U_last, dt_last) if U_last is not None else (None, None)
            U_last, dt_last = U, step
            emit(U, t, res.U, t + step)
            if on_step is not None:
                on_step(res.U, U, step, t + step)
            U, t = res.U, t + step
            stats["steps"] += 1
            stats["smallest_step_s"] = min(stats["smallest_step_s"], step)
            factor = control.max_growth if err == 0.0 else control.safety * err ** -0.5
            dt = step * min(control.max_growth, max(1.0 / control.max_growth, factor))
        t = target
        U_kink = U_last  # None if no step was taken since the last breakpoint
        U_last = U_older = None  # a breakpoint: the next step starts without history
        if on_checkpoint is not None and np.any(np.abs(checkpoint_times - t) <= 1e-9 * max(1.0, abs(t))):
            stats["factorisations"] = factorisations_before + cache.factorisations
            factorisations_before, cache = stats["factorisations"], NewtonCache(control.lu_ordering)
            on_checkpoint({"U": U.copy(), "U_before": None if U_kink is None else U_kink.copy(), "t_s": t,
                           "dt_s": dt, "dt_last_s": dt_last, "out_index": out_index,
                           "observations": list(observations), "stats": dict(stats)})
    emit(U, t, U, t)
    stats["factorisations"] = factorisations_before + cache.factorisations
    return IntegrationResult(observations, **stats, wall_time_s=time.perf_counter() - start)
