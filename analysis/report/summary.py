"""The run summary (``summary.json``): every iteration's results and execution, and the run's final optimum.

Per iteration, ``results`` (box, model scores, sampled displacement, predicted and verified optimum)
depends only on the config and seed, and ``execution`` (cache hits, wall time) on how the run went.
:attr:`RunSummary.final` is the run's answer, the best verified optimum of any iteration (usually the
last), compared with the iteration-0 box centre and the best iteration-0 sampled cycle; every table,
plot and caption that says "final" reads it there. The tables and their Markdown, HTML and RST
renderings are in :mod:`analysis.report.render`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from analysis.cycle.box import Box
from analysis.features.extract import Features
from analysis.optimise.objective import Objective
from analysis.report.results import (
    OMIT_NONE,
    FineCheck,
    IterationMetrics,
    Optimum,
    ResultFile,
    ResultFormatError,
    Verification,
    from_mapping,
    to_mapping,
)

__all__ = ["ModelScore", "DxRange", "SampledSummary", "OptimumSummary", "CentreSummary", "IterationResults",
           "CacheCount", "Execution", "IterationSummary", "LastOptimum", "FinalOptimum", "RunSummary",
           "iteration_summary", "final_optimum"]


@dataclass(frozen=True)
class ModelScore:
    """The iteration's model on its held-out simulations (one-step Gammas, free-run error in mean dx)."""

    gamma_r_dot: float
    gamma_xi: float
    free_run_dx_rel_error: float
    train_simulations: int


@dataclass(frozen=True)
class DxRange:
    """Mean, least and largest displacement per cycle, %BL."""

    mean: float
    min: float
    max: float


@dataclass(frozen=True)
class SampledSummary:
    """The iteration's sampled simulations: cycles, displacement and the best sampled cycle's F."""

    simulations: int
    cycles_simulated: int
    cycles_measured: int
    dx_percent_per_cycle: DxRange
    best_F: float
    best_params: list[float]


@dataclass(frozen=True)
class OptimumSummary:
    """The iteration's optimum, predicted and verified."""

    params: dict[str, float]
    dx_pred_percent: float
    dx_verified_percent: float
    dx_rel_error: float | None
    F_pred: float
    F_verified: float
    t_cycle_h: float


@dataclass(frozen=True)
class CentreSummary:
    """The iteration-0 box centre, predicted and verified."""

    F_pred: float
    F_verified: float
    dx_verified_percent: float


@dataclass(frozen=True)
class AcquisitionSummary:
    """An acquisition, verified: its parameters, the Gaussian process's mean and sd of F there, and F verified."""

    sim: str
    params: dict[str, float]
    F_mean: float
    F_sd: float
    F_verified: float
    dx_verified_percent: float
    t_cycle_h: float


@dataclass(frozen=True)
class IterationResults:
    """What an iteration found; it depends on the config and the seed only."""

    box: dict[str, list[float]]
    model: ModelScore
    sampled: SampledSummary
    optimum: OptimumSummary
    centre: CentreSummary | None = field(default=None, metadata=OMIT_NONE)
    acquisitions: list[AcquisitionSummary] = field(default_factory=list)

    @property
    def best_F(self) -> float:
        """The best verified F of the iteration (optimum, centre, acquisitions)."""
        return max([self.optimum.F_verified] + ([self.centre.F_verified] if self.centre else [])
                   + [a.F_verified for a in self.acquisitions])


@dataclass(frozen=True)
class CacheCount:
    hits: int
    misses: int


@dataclass(frozen=True)
class Execution:
    """How the iteration ran: its simulations, the cycles they simulated (warm-ups included), cache hits and
    summed wall time (s)."""

    simulations: int
    cycles: int
    cache: CacheCount
    wall_time_s: float


@dataclass(frozen=True)
class IterationSummary:
    results: IterationResults
    execution: Execution


@dataclass(frozen=True)
class LastOptimum:
    """The last iteration's optimum, for comparison with the final one."""

    iteration: int
    params: dict[str, float]
    F_verified: float
    F_pred: float
    dx_verified_percent: float
    dx_pred_percent: float
    dx_rel_error: float | None


@dataclass(frozen=True)
class FinalOptimum:
    """The run's answer: the best verified cycle of any iteration (a model optimum or an acquisition, ``source``),
    and its margins in F over the best iteration-0 sampled cycle and (when verified) the iteration-0 box centre.

    For an acquisition the prediction is the Gaussian process's, made before it was simulated: ``F_pred`` is
    its mean ``F`` and ``dx_pred_percent`` that mean as a displacement (``F_pred + lambda t_cycle``)."""

    iteration: int
    source: str
    params: dict[str, float]
    F_verified: float
    F_pred: float
    dx_verified_percent: float
    dx_pred_percent: float | None
    dx_rel_error: float | None
    margin_over_best_sampled_F: float
    margin_over_centre_F: float | None = field(default=None, metadata=OMIT_NONE)
    last: LastOptimum | None = None


def iteration_summary(features: list[Features], notes: list[dict], metrics: IterationMetrics, box: Box,
                      optimum: Optimum, verify: Verification) -> IterationSummary:
    """Summarise one iteration.

    Parameters
    ----------
    features : list of Features
        The sampled (training and test) simulations.
    notes : list of dict
        Provenance notes of every simulation of the iteration, verification runs included.
    metrics, box, optimum, verify
        The iteration's ``metrics.json``, ``box.json``, ``optimum.json`` and ``verify.json``.
    """
    if not features:
        raise ValueError("an iteration summary needs at least one simulation")
    dx = np.concatenate([f.dx_percent[f.warmup_cycles:] for f in features])
    hits = sum(bool(n["cache_hit"]) for n in notes)
    o = verify.optimum
    periodic = [o] + ([verify.centre] if verify.centre else []) + list(verify.acquisitions)
    cycles = (sum(f.cycle_params.shape[0] for f in features)
              + sum(features[0].warmup_cycles + len(m.dx_verified_per_cycle) for m in periodic))
    results = IterationResults(
        box={n: [float(lo), float(hi)] for n, lo, hi in zip(box.names, box.low, box.high)},
        model=ModelScore(metrics.gamma_r_dot, metrics.gamma_xi, metrics.free_run_dx_rel_error,
                         metrics.train_simulations),
        sampled=SampledSummary(len(features), int(sum(f.cycle_params.shape[0] for f in features)), int(dx.size),
                               DxRange(float(dx.mean()), float(dx.min()), float(dx.max())), optimum.sampled.best_F,
                               optimum.sampled.best_params),
        optimum=OptimumSummary(o.params, o.dx_pred_percent, o.dx_verified_percent, o.dx_rel_error, o.F_pred,
                               o.F_verified, o.t_cycle_h),
        centre=(None if verify.centre is None else
                CentreSummary(verify.centre.F_pred, verify.centre.F_verified, verify.centre.dx_verified_percent)),
        acquisitions=[AcquisitionSummary(f"acq{j:02d}", a.params, a.F_mean, a.F_sd, a.F_verified,
                                         a.dx_verified_percent, a.t_cycle_h) for j, a in enumerate(verify.acquisitions)],
    )
    wall = float(sum(n.get("wall_time_s", 0.0) for n in notes) + (metrics.fit_time_s or 0.0) + optimum.wall_time_s)
    return IterationSummary(results, Execution(len(notes), int(cycles), CacheCount(hits, len(notes) - hits), wall))


def final_optimum(iterations: dict[int, IterationSummary]) -> FinalOptimum:
    """The run's answer, the best verified cycle of any iteration, against the iteration-0 baselines.

    Every iteration's optimum and acquisitions are simulated (verified), so the run's answer is the one that
    verified best (the incumbent, as an optimiser reports its best point so far), not necessarily the last:
    an iteration whose model optimum verifies below an earlier one has not improved on it. Ties go to the
    earlier candidate (an iteration's optimum before its acquisitions). ``last`` keeps the last iteration's
    optimum for comparison.
    """
    order = sorted(iterations)
    first = iterations[order[0]].results
    # every verified candidate, in run order: each iteration's optimum, then its acquisitions
    candidates = []
    for k in order:
        r = iterations[k].results
        o = r.optimum
        candidates.append(FinalOptimum(k, "optimum", o.params, o.F_verified, o.F_pred, o.dx_verified_percent,
                                       o.dx_pred_percent, o.dx_rel_error, 0.0))
        for a in r.acquisitions:
            # F = dx - lambda t_cycle at the same cycle: the process's mean F as a displacement
            dx_pred = a.F_mean + (a.dx_verified_percent - a.F_verified)
            error = abs(dx_pred / a.dx_verified_percent - 1) if a.dx_verified_percent else None
            candidates.append(FinalOptimum(k, a.sim, a.params, a.F_verified, a.F_mean, a.dx_verified_percent,
                                           dx_pred, error, 0.0))
    best = candidates[int(np.argmax([c.F_verified for c in candidates]))]  # ties: the earliest
    last = iterations[order[-1]].results.optimum
    return dataclasses.replace(
        best, margin_over_best_sampled_F=best.F_verified - first.sampled.best_F,
        margin_over_centre_F=None if first.centre is None else best.F_verified - first.centre.F_verified,
        last=LastOptimum(order[-1], last.params, last.F_verified, last.F_pred, last.dx_verified_percent,
                         last.dx_pred_percent, last.dx_rel_error))


@dataclass(frozen=True)
class RunSummary(ResultFile):
    """``summary.json``: a run's name, plant, seed and objective, its iterations, and :attr:`final`.

    ``iterations`` maps the iteration number to its summary (JSON keys are the numbers as strings).
    """

    FORMAT = "gelcrawl-summary/2"
    run: str
    plant: str
    seed: int
    lambda_percent_per_h: float
    parameterisation: str
    iterations: dict[int, IterationSummary]
    fine_check: FineCheck | None = None

    @classmethod
    def of(cls, run: dict, objective: Objective, iterations: dict[int, IterationSummary],
           fine_check: FineCheck | None = None) -> RunSummary:
        """The summary of ``run`` (its ``run``, ``plant`` and ``seed``) scored by ``objective``, with the fine
        check of its answer if it has one.

        Raises
        ------
        ValueError
            Without iterations, or if ``fine_check`` checked another cycle than the run's answer.
        """
        if not iterations:
            raise ValueError(f"run {run['run']}: a summary needs at least one iteration")
        return cls(run["run"], run["plant"], int(run["seed"]), objective.lambda_percent_per_h,
                   objective.parameterisation, dict(sorted(iterations.items())), fine_check)

    def __post_init__(self) -> None:
        check = self.fine_check
        if check is not None and self.iterations:
            final = self.final
            if (check.iteration, check.source) != (final.iteration, final.source):
                raise ValueError(f"run {self.run}: the fine check re-simulated iteration {check.iteration}'s "
                                 f"{check.source}, but the run's answer is iteration {final.iteration}'s "
                                 f"{final.source}")

    @property
    def final(self) -> FinalOptimum:
        """The run's answer (:func:`final_optimum`)."""
        return final_optimum(self.iterations)

    def to_json(self) -> dict:
        return {"format": self.FORMAT, "run": self.run, "plant": self.plant, "seed": self.seed,
                "lambda_percent_per_h": self.lambda_percent_per_h, "parameterisation": self.parameterisation,
                "iterations": {str(k): to_mapping(v) for k, v in self.iterations.items()},
                "final": to_mapping(self.final),
                **({} if self.fine_check is None else {"fine_check": self.fine_check.to_json()})}

    @classmethod
    def from_json(cls, doc: dict, source: str = "summary") -> RunSummary:
        doc = cls.fields_of(doc, source)
        try:
            iterations = {int(k): from_mapping(IterationSummary, v, f"{source}.iterations.{k}")
                          for k, v in doc["iterations"].items()}
            fine = (None if doc.get("fine_check") is None else
                    FineCheck.from_json(doc["fine_check"], f"{source}.fine_check"))
            out = cls(doc["run"], doc["plant"], doc["seed"], doc["lambda_percent_per_h"], doc["parameterisation"],
                      dict(sorted(iterations.items())), fine)
        except KeyError as exc:
            raise ResultFormatError(f"{source}: no key {exc.args[0]!r}") from None
        if "final" in doc and doc["final"] != to_mapping(out.final):
            raise ResultFormatError(f"{source}: its 'final' is not the best verified optimum of its iterations")
        return out
