"""Optimise the temperature cycle on the chained model (docs/design.md, section 8).

Objective to maximise: :class:`analysis.optimise.objective.Objective` of the model's
forward displacement per cycle (% of body length) of the cycle ``p`` repeated
periodically (``prediction_cycles`` cycles, the first discarded as a
transient).

SLSQP works in box-normalised coordinates ``z = (p - low) / width`` in
``[0, 1]``, so the finite-difference step ``fd_step`` scales with the box.
Gradients are central differences (one-sided at a bound) evaluated with the
objective in one batched model call. Starts: the box centre, the best sampled
cycle, and ``random_starts`` scrambled Halton points. Every start is kept in
the result; a start whose SLSQP run reports failure raises an
:class:`OptimisationWarning` (logged in the workflow) and is counted in the
result's ``message``. Optionally a trust region (:mod:`analysis.optimise.trust`) keeps
every candidate within a distance of the sampled training cycles. The result follows the field names of SciPy's
``OptimizeResult`` (``x``, ``fun``, ``success``, ``message``, ``nfev``,
``nit``), with ``fun`` the maximised ``F``.
"""

from __future__ import annotations

import warnings
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize
from scipy.stats import qmc

from analysis.cycle.box import Box
from analysis.model.chained import ChainedModel
from analysis.optimise.objective import Objective
from analysis.optimise.trust import DataDistance

__all__ = ["CycleObjective", "OptimisationWarning", "StartResult", "OptimisationResult", "optimise_cycle",
           "shrink_box", "TRUST_PENALTY", "TRUST_TOLERANCE"]

TRUST_TOLERANCE = 1e-6
"""How far (box-normalised) an SLSQP end point may lie outside the trust radius and still count as inside."""

TRUST_PENALTY = 1000.0
"""Weight of the trust region's exterior penalty, % body length per squared box-normalised distance."""


def shrink_box(box: Box, centre: np.ndarray, factor: float, full: Box) -> Box:
    """The next iteration's box: ``factor`` times the width, centred on ``centre``, shifted into ``full``.

    Raises
    ------
    ValueError
        If ``factor`` is outside (0, 1) or ``centre`` has the wrong length.
    """
    if isinstance(factor, bool) or not isinstance(factor, (int, float)) or not 0 < factor < 1:
        raise ValueError(f"shrink factor must be a number in (0, 1), got {factor!r}")
    centre = np.asarray(centre, dtype=float)
    if centre.shape != box.low.shape:
        raise ValueError(f"centre needs {box.low.size} values, got shape {centre.shape}")
    width = factor * box.width
    low = centre - width / 2
    low = np.clip(low, full.low, full.high - width)  # shift, never squeeze
    return Box(box.names, low, low + width)


class OptimisationWarning(RuntimeWarning):
    """An SLSQP start did not converge (the start is kept in the result)."""


class CycleObjective:
    """``F(p)`` of cycle parameters on a fitted model, batched over candidates.

    Parameters
    ----------
    model : ChainedModel
    objective : Objective
        ``F = dx - lambda t_cycle`` and the parameterisation of ``p``.
    prediction_cycles : int
        Cycles predicted per candidate; the first is a transient.
    initial_temperature_C : float

    Attributes
    ----------
    evaluations : int
        Candidates evaluated on the model so far.
    """

    def __init__(self, model: ChainedModel, objective: Objective, prediction_cycles: int = 4,
                 initial_temperature_C: float = 50.0):
        if int(prediction_cycles) != prediction_cycles or prediction_cycles < 2:
            raise ValueError(f"prediction_cycles must be an integer >= 2, got {prediction_cycles!r}")
        self.model = model
        self.objective = objective
        self.prediction_cycles = int(prediction_cycles)
        self.initial_temperature_C = initial_temperature_C
        self.evaluations = 0

    def displacement(self, params: np.ndarray) -> np.ndarray:
        """Predicted periodic displacement per cycle (% BL), shape (m,), for params of shape (m, p)."""
        params = np.atleast_2d(params)
        batch = np.repeat(params[:, None, :], self.prediction_cycles, axis=1)
        self.evaluations += len(params)
        return self.model.simulate(batch, self.objective.parameterisation, self.initial_temperature_C).dx_percent

    def __call__(self, params: np.ndarray) -> np.ndarray:
        """``F`` for params of shape (m, p), shape (m,)."""
        params = np.atleast_2d(params)
        return self.objective(self.displacement(params), params)


@dataclass(frozen=True)
class StartResult:
    """One SLSQP run, in parameter units (SciPy's field names; ``fun`` is the maximised ``F``).

    Attributes
    ----------
    label : str
        Where it started ("box centre", "best sampled cycle", "halton <i>").
    x0, x : ndarray, shape (p,)
        Start and end.
    fun : float
        ``F`` at ``x``, % body length per cycle.
    success : bool
    status : int
        SLSQP's exit mode (0: converged).
    message : str
    nit : int
        SLSQP iterations.
    nfev : int
        Objective evaluations SLSQP asked for (each a batch of ``2 p + 1`` model candidates).
    """

    label: str
    x0: np.ndarray
    x: np.ndarray
    fun: float
    success: bool
    status: int
    message: str
    nit: int
    nfev: int


@dataclass(frozen=True)
class OptimisationResult:
    """The best start and every start (SciPy's field names; ``fun`` is the maximised ``F``).

    Attributes
    ----------
    x : ndarray, shape (p,)
        The best start's end point.
    fun : float
        ``F`` at ``x``.
    dx_percent, t_cycle_h : float
        Predicted displacement per cycle (% BL) and cycle time (h) at ``x``.
    success : bool
        Whether the best start converged.
    message : str
        The best start's SLSQP message and how many starts failed.
    nfev : int
        Candidates evaluated on the model (all starts, gradients included).
    nit : int
        SLSQP iterations over all starts.
    starts : tuple of StartResult
    """

    x: np.ndarray
    fun: float
    dx_percent: float
    t_cycle_h: float
    success: bool
    message: str
    nfev: int
    nit: int
    starts: tuple[StartResult, ...]


def _slsqp(objective: CycleObjective, box: Box, z0: np.ndarray, fd_step: float, maxiter: int, ftol: float,
           trust: tuple[DataDistance, float] | None = None, trust_penalty: float = 0.0):
    cache: dict = {}

    def batch(z):
        key = z.tobytes()
        if key not in cache:
            cache.clear()
            p = len(z)
            zp = np.minimum(z + fd_step, 1.0)
            zm = np.maximum(z - fd_step, 0.0)
            cand = np.vstack([z, z + np.diag(zp - z), z + np.diag(zm - z)])
            F = objective(box.low + cand * box.width)
            value, grad = F[0], (F[1:p + 1] - F[p + 1:]) / (zp - zm)
            if trust is not None:  # the penalty and its exact gradient (a difference across its kink is biased)
                distance, radius = trust
                excess = max(float(distance(z)) - radius, 0.0)
                if excess > 0:
                    value = value - trust_penalty * excess**2
                    grad = grad - 2 * trust_penalty * excess * distance.gradient(z)
            cache[key] = (-value, -grad)
        return cache[key]

    return minimize(lambda z: batch(z)[0], z0, jac=lambda z: batch(z)[1], method="SLSQP",
                    bounds=[(0.0, 1.0)] * len(z0), options={"maxiter": maxiter, "ftol": ftol})


def _slsqp_start(task: tuple) -> tuple:
    """One SLSQP start in a worker process: the result's fields and the model candidates it evaluated."""
    objective, box, z0, fd_step, maxiter, ftol, trust, trust_penalty = task
    before = objective.evaluations
    res = _slsqp(objective, box, z0, fd_step, maxiter, ftol, trust, trust_penalty)
    return res.x, bool(res.success), int(res.status), str(res.message), int(res.nit), int(res.nfev), \
        objective.evaluations - before


def _pull_inside(z: np.ndarray, z0: np.ndarray, distance: DataDistance, radius: float) -> tuple[np.ndarray, bool]:
    """The point nearest ``z`` inside the trust region on the segment to an anchor inside it.

    The penalised SLSQP run ends just outside the boundary (by about ``|grad F| / (2 trust_penalty)``). The anchor
    is the start ``z0`` if it lies inside, else the most interior training cycle; 40 bisections leave
    the point within ``2^-40`` of the segment's crossing. Returns ``(z, False)`` when no anchor lies inside.
    """
    if distance(z0) <= radius:
        anchor = z0
    else:
        anchor = distance.points[int(np.argmin(distance(distance.points)))]
        if distance(anchor) > radius:
            return z, False
    lo, hi = 0.0, 1.0  # fraction of the way from the anchor to z; lo stays inside
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if distance(anchor + mid * (z - anchor)) <= radius:
            lo = mid
        else:
            hi = mid
    return np.clip(anchor + lo * (z - anchor), 0.0, 1.0), True


def optimise_cycle(objective: CycleObjective, box: Box, best_sampled: np.ndarray | None = None,
                   random_starts: int = 4, fd_step: float = 0.01, seed: int = 0, maxiter: int = 100,
                   ftol: float = 1e-9, trust: tuple[DataDistance, float] | None = None,
                   trust_penalty: float = TRUST_PENALTY, workers: int = 1) -> OptimisationResult:
    """Maximise ``objective`` inside ``box`` from several starts.

    Parameters
    ----------
    objective : CycleObjective
    box : Box
    best_sampled : ndarray, shape (p,), optional
        The best sampled cycle (a start; clipped into the box).
    random_starts : int
        Scrambled Halton starts, seeded by ``seed``.
    fd_step : float
        Finite-difference step as a fraction of the box width.
    maxiter, ftol
        SLSQP's iteration limit and objective tolerance per start.
    trust : (DataDistance, float), optional
        A trust region (:mod:`analysis.optimise.trust`): the distance to the sampled cycles, in this box's
        normalised coordinates, and the largest allowed distance. SLSQP maximises the penalised
        ``F - trust_penalty * max(0, d(z) - radius)^2`` (an exterior penalty, smooth: with the distance
        as an SLSQP inequality constraint every start of the crawler's iteration 0 hit the iteration
        limit, oscillating about the curved boundary; with the penalty they converge in tens of
        iterations at a tenth of the model evaluations), and the best start is chosen among those that end inside
        it (within ``TRUST_TOLERANCE``; an end point outside is first pulled back inside along the segment
        to its start, or to the most interior training cycle; if none ends inside, the one closest to it,
        with a warning). The reported ``F`` is never penalised.
    trust_penalty : float
        The penalty weight, % BL per squared box-normalised distance (default ``TRUST_PENALTY``): a
        candidate 0.01 outside loses 0.1 % BL, so SLSQP ends within about ``|grad F| / (2 trust_penalty)``
        of the boundary and the end point is pulled back onto it.
    workers : int
        Processes that run the starts; 1 runs them here, one after the other. A start run in a worker
        agrees with the same start run here only to round-off in general (1e-13 in F on the swimmer's
        main job), so results depend on this number in their last bits.

    Returns
    -------
    OptimisationResult

    Warns
    -----
    OptimisationWarning
        For each start whose SLSQP run did not converge (it stays in ``starts``).
    """
    if not 0 < fd_step < 0.5:
        raise ValueError(f"fd_step must be in (0, 0.5) of the box width, got {fd_step!r}")
    starts = [("box centre", np.full(len(box.names), 0.5))]
    if best_sampled is not None:
        starts.append(("best sampled cycle", np.clip((np.asarray(best_sampled) - box.low) / box.width, 0, 1)))
    if random_starts:
        halton = qmc.Halton(d=len(box.names), scramble=True, seed=seed)
        starts += [(f"halton {i}", z) for i, z in enumerate(halton.random(random_starts))]
    if int(workers) != workers or workers < 1:
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    tasks = [(objective, box, z0, fd_step, maxiter, ftol, trust, trust_penalty) for _, z0 in starts]
    if workers > 1 and len(tasks) > 1:
        with ProcessPoolExecutor(min(int(workers), len(tasks))) as pool:
            runs = list(pool.map(_slsqp_start, tasks))
        objective.evaluations += sum(run[-1] for run in runs)
    else:
        runs = [_slsqp_start(task) for task in tasks]
    results = []
    for (label, z0), (x_end, success, status, message, nit, nfev, _) in zip(starts, runs):
        z = np.clip(x_end, 0.0, 1.0)
        if trust is not None and trust[0](z) > trust[1] + TRUST_TOLERANCE:
            z, pulled = _pull_inside(z, z0, *trust)
            if pulled:
                message += " (end point pulled back inside the trust region)"
        x = box.low + z * box.width
        F = float(objective(x[None])[0])
        if not success:
            warnings.warn(f"SLSQP from the {label} did not converge: {message} (F = {F:.5g} at "
                          f"{dict(zip(box.names, np.round(x, 4).tolist()))})", OptimisationWarning, stacklevel=2)
        results.append(StartResult(label, box.low + z0 * box.width, x, F, success, status, message, nit, nfev))
    candidates = results
    if trust is not None:
        distance, radius = trust
        excess = np.array([distance((r.x - box.low) / box.width) - radius for r in results])
        inside = [r for r, e in zip(results, excess) if e <= TRUST_TOLERANCE]
        if inside:
            candidates = inside
        else:
            candidates = [results[int(np.argmin(excess))]]
            warnings.warn(f"no SLSQP start ended inside the trust region (radius {radius:.4g}); keeping the one "
                          f"closest to it ({excess.min():.3g} outside)", OptimisationWarning, stacklevel=2)
    best = max(candidates, key=lambda r: r.fun)
    dx = float(objective.displacement(best.x[None])[0])
    failed = [r.label for r in results if not r.success]
    message = (f"best of {len(results)} starts (from the {best.label}): {best.message}; "
               + (f"{len(failed)} did not converge ({', '.join(failed)})" if failed else "every start converged"))
    return OptimisationResult(best.x, best.fun, dx, float(objective.objective.t_cycle_h(best.x)[0]), best.success,
                              message, objective.evaluations, sum(r.nit for r in results), tuple(results))
