"""The fine check's steps: the run's answer and the iteration-0 centre simulated again on finer plant settings.

The run's answer is its best verified cycle of any iteration (:func:`final_answer`, the same choice as
:func:`analysis.report.summary.final_optimum`, which the summary checks against it); both it and the
iteration-0 box centre get the verification's periodic schedule, are simulated with the finer settings by
the simulation job (rule ``simulate_fine``), and :func:`write_fine_check` puts the two measurements side
by side.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path

import numpy as np

from analysis.cycle.box import Box
from analysis.features.extract import read_features
from analysis.optimise.objective import Objective
from analysis.pipeline.steps import by_iteration
from analysis.pipeline.steps.simulate import write_plant_settings
from analysis.pipeline.steps.verify import verified_objective, write_cycle_schedule
from analysis.report.convergence import richardson
from analysis.report.results import FineCheck, FineCycle, MeasuredCycle, Verification
from fea.core.atomic import write_json_atomic

__all__ = ["write_fine_settings", "final_answer", "write_fine_schedules", "fine_cycle", "write_fine_check"]

log = logging.getLogger(__name__)


def write_fine_settings(settings: dict, out: str | Path) -> None:
    """A fine-check level's plant settings file: the run's plant section with the level's settings merged on."""
    write_plant_settings(settings, out)


def final_answer(verifications: dict[int, Verification]) -> tuple[int, str, dict[str, float], MeasuredCycle]:
    """The best verified cycle of any iteration: ``(iteration, source, params, measurement)``.

    Candidates in run order (each iteration's optimum, then its acquisitions ``acq00, acq01, ...``); ties
    go to the earliest, as in :func:`analysis.report.summary.final_optimum`.
    """
    if not verifications:
        raise ValueError("the run's answer needs at least one iteration's verify.json")
    candidates = []
    for k in sorted(verifications):
        v = verifications[k]
        candidates.append((k, "optimum", v.optimum.params, v.optimum))
        candidates += [(k, f"acq{j:02d}", a.params, a) for j, a in enumerate(v.acquisitions)]
    return candidates[int(np.argmax([c[3].F_verified for c in candidates]))]


def write_fine_schedules(verifications: list[str], first_box: str, waveform: dict, warmup_cycles: int,
                         cycles: int, out_final: str | Path, out_centre: str | Path, out_choice: str | Path) -> None:
    """The periodic schedules of the run's answer and of the iteration-0 box centre, and which answer it is.

    ``verifications`` holds every iteration's ``verify.json`` and ``first_box`` iteration 0's ``box.json``;
    ``out_choice`` gets ``{"iteration", "source", "params"}`` of the answer.
    """
    k, source, params, _ = final_answer({i: Verification.read(p[0]) for i, p in by_iteration(verifications).items()})
    box = Box.from_json(first_box)
    write_cycle_schedule(np.array([params[n] for n in box.names]), waveform, warmup_cycles + cycles, out_final)
    write_cycle_schedule(box.centre, waveform, warmup_cycles + cycles, out_centre)
    write_json_atomic(out_choice, {"iteration": k, "source": source, "params": params})
    log.info("fine check of iteration %d's %s and of the iteration-0 centre", k, source)


def fine_cycle(label: str, params: dict[str, float], coarse: MeasuredCycle, levels: list[MeasuredCycle],
               ratio: float) -> FineCycle:
    """A cycle's measurement on the run's settings beside its measurements on the finer ``levels``.

    With two levels the three displacements are extrapolated (:func:`analysis.report.convergence.richardson`)
    and the run's error is taken against the extrapolation, else against the finest level.
    """
    if not levels:
        raise ValueError(f"the fine check of the {label} needs at least one finer level")
    dx = coarse.dx_verified_percent
    fine = [m.dx_verified_percent for m in levels]
    estimate = richardson([dx, *fine], ratio) if len(fine) == 2 else None
    extrapolated = None if estimate is None or math.isnan(estimate["extrapolated"]) else estimate["extrapolated"]
    reference = fine[-1] if extrapolated is None else extrapolated
    return FineCycle(label=label, params=params, dx_verified_percent=dx, F_verified=coarse.F_verified,
                     dx_levels_percent=fine, F_levels=[m.F_verified for m in levels],
                     order=None if extrapolated is None else estimate["order"], dx_extrapolated_percent=extrapolated,
                     discretisation_error=dx / reference - 1 if reference else None)


def write_fine_check(verifications: list[str], first_box: str, final_features: list[str],
                     centre_features: list[str], objective: Objective, levels: list[dict], ratio: float,
                     out: str | Path) -> FineCheck:
    """``fine_check.json``: the answer's and the centre's verified ``dx`` and ``F`` on every level.

    ``levels`` are the plant settings each level changed, coarse to fine, and the features the fine
    simulations' in the same order; ``ratio`` the refinement ratio from one to the next.
    """
    if not len(final_features) == len(centre_features) == len(levels):
        raise ValueError(f"{len(levels)} fine-check levels need as many final and centre simulations; got "
                         f"{len(final_features)} and {len(centre_features)}")
    verified = {i: Verification.read(p[0]) for i, p in by_iteration(verifications).items()}
    k, source, params, coarse = final_answer(verified)
    centre = verified[min(verified)].centre
    box = Box.from_json(first_box)

    def measured(paths: list[str]) -> list[MeasuredCycle]:
        return [verified_objective(read_features(p), objective) for p in paths]

    doc = FineCheck(
        levels=[dict(level) for level in levels], refinement_ratio=float(ratio), iteration=k, source=source,
        final=fine_cycle("final answer", params, coarse, measured(final_features), ratio),
        centre=None if centre is None else fine_cycle(
            "iteration-0 box centre", dict(zip(box.names, box.centre.tolist())), centre,
            measured(centre_features), ratio))
    doc.write(out)
    for c in (doc.final, doc.centre):
        if c is not None:
            log.info("fine check, %s: dx %.4f %%BL on the run's settings, %s on the levels, extrapolated %s, "
                     "error %s", c.label, c.dx_verified_percent, ", ".join(f"{v:.4f}" for v in c.dx_levels_percent),
                     "n/a" if c.dx_extrapolated_percent is None else f"{c.dx_extrapolated_percent:.4f}",
                     "n/a" if c.discretisation_error is None else f"{c.discretisation_error:+.2%}")
    return doc
