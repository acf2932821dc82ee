"""Adaptive backward-Euler time stepping driven by a temperature schedule.

Each step solves the coupled problem at the step's end temperature
(:func:`fea.fem.newton.solve_step`). Step control:

* steps never cross a schedule breakpoint or an output time: they land on them;
* the bath temperature may change by at most ``max_dT_K`` per step;
* after an easy step (at most ``easy_iterations`` Newton iterations) the next
  step grows by ``growth``; a failed step is retried at half the size;
* Newton starts from the linear extrapolation of the previous step's
  increment. The free bilayer needs this: a soft bending mode and the stiff,
  nonlinear volumetric response leave Newton a tiny radius of quadratic
  convergence, and from the previous state each 0.25 K step took 12-15
  iterations and stalled after 1.25 K; with the predictor it takes 4-7;
* steps are never shorter than ``min_dt_s`` (except to land on a target),
  which should be at least ``0.2 h^2 / D_c``: shorter steps after a sudden
  change leave a diffusion layer thinner than an element and ``mu``
  undershoots (see ``tests/fea/test_kinetics.py``). A Newton failure at the
  minimum step raises :class:`ConvergenceError` with the time, the step and
  the residual history.

The state at every output time is passed to ``observe`` and collected.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from fea.fem.assembly import Discretisation
from fea.core.errors import ConvergenceError
from fea.fem.newton import solve_step
from fea.core.schedule import Schedule

__all__ = ["StepControl", "integrate"]

C_TO_K = 273.15


@dataclass(frozen=True)
class StepControl:
    """Step-size limits (s, K) and the growth rule."""

    initial_dt_s: float = 60.0
    min_dt_s: float = 1.0
    max_dt_s: float = 600.0
    max_dT_K: float = 0.5
    growth: float = 1.5
    easy_iterations: int = 4


def integrate(disc: Discretisation, schedule: Schedule, U0: np.ndarray, fixed: np.ndarray,
              output_times: np.ndarray, observe: Callable[[np.ndarray, float], np.ndarray],
              control: StepControl, body_force: np.ndarray = np.zeros(2)) -> tuple[list, dict]:
    """March from the first breakpoint to the last.

    Parameters
    ----------
    U0 : ndarray, shape (n_dof,)
        State at ``schedule.time_s[0]`` (prescribed values included).
    fixed : ndarray of int
        Prescribed dofs (their values stay those of ``U0``).
    output_times : ndarray, shape (m,)
        Increasing times inside the schedule; ``observe(U, T_K)`` is called at each.

    Returns
    -------
    observations : list
        ``observe`` at every output time.
    stats : dict
        ``steps``, ``newton_iterations``, ``rejected_steps``, ``wall_time_s``.
    """
    start = time.perf_counter()
    targets = np.union1d(schedule.time_s, output_times)
    t = float(schedule.time_s[0])
    U = U0.copy()
    observations = []
    out_index = 0
    if abs(output_times[0] - t) <= 1e-9 * max(1.0, abs(t)):
        observations.append(observe(U, float(schedule.temperature_at([t])[0]) + C_TO_K))
        out_index = 1
    dt = control.initial_dt_s
    stats = {"steps": 0, "newton_iterations": 0, "rejected_steps": 0}
    free = np.setdiff1d(np.arange(len(U0)), fixed)
    last_increment, last_step = np.zeros_like(U0), None
    for target in targets[targets > t + 1e-9]:
        while t < target - 1e-9 * max(1.0, target):
            seg = min(int(np.searchsorted(schedule.time_s, t, side="right")) - 1, len(schedule.time_s) - 2)
            slope = abs(schedule.temperature_C[seg + 1] - schedule.temperature_C[seg]) / (
                schedule.time_s[seg + 1] - schedule.time_s[seg])
            limit = control.max_dT_K / slope if slope > 0 else np.inf
            step = min(dt, control.max_dt_s, limit, target - t)
            if target - t - step < 0.25 * step:  # avoid a sliver before the target
                step = target - t
            while True:
                T_end = float(schedule.temperature_at([t + step])[0]) + C_TO_K
                guess = U.copy()
                if last_step is not None:  # linear extrapolation of the last step's increment
                    guess[free] += (step / last_step) * last_increment[free]
                try:
                    res = solve_step(disc, guess, U, T_end, step, fixed, body_force)
                    break
                except ConvergenceError as exc:
                    stats["rejected_steps"] += 1
                    if step <= control.min_dt_s * (1 + 1e-12):
                        raise ConvergenceError(f"step failed at the minimum step {step:g} s from t = {t:g} s "
                                               f"(T = {T_end - C_TO_K:.3f} C): {exc}") from None
                    step = max(0.5 * step, control.min_dt_s)
            last_increment, last_step = res.U - U, step
            U, t = res.U, t + step
            stats["steps"] += 1
            stats["newton_iterations"] += res.iterations
            dt = step * control.growth if res.iterations <= control.easy_iterations else step
            dt = max(dt, control.min_dt_s)
        t = float(target)
        while out_index < len(output_times) and abs(output_times[out_index] - t) <= 1e-9 * max(1.0, t):
            observations.append(observe(U, float(schedule.temperature_at([t])[0]) + C_TO_K))
            out_index += 1
    stats["wall_time_s"] = time.perf_counter() - start
    return observations, stats
