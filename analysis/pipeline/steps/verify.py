"""The verify rules' steps: the optimum's (and the centre's) periodic schedule and its verified F."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from analysis.cycle.box import Box
from analysis.cycle.waveforms import build_schedule
from analysis.features.extract import Features, read_features
from analysis.optimise.objective import Objective
from analysis.report.results import (Acquisition, MeasuredCycle, Optimum, Verification, VerifiedAcquisition,
                                     VerifiedCentre, VerifiedOptimum)
from fea.core.atomic import read_json, write_json_atomic

__all__ = ["write_periodic_schedule", "write_cycle_schedule", "verified_objective", "write_verification",
           "progress_line"]

log = logging.getLogger(__name__)


def write_periodic_schedule(which: str, source: str, waveform: dict, warmup_cycles: int, cycles: int,
                            out: str | Path) -> None:
    """A verification schedule: one cycle repeated ``warmup_cycles + cycles`` times.

    ``which`` is ``"optimum"`` (``source`` is ``optimum.json``) or ``"centre"``
    (``source`` is ``box.json``; the box centre is run).
    """
    if which == "optimum":
        params = np.array(Optimum.read(source).x)
    elif which == "centre":
        params = Box.from_json(source).centre
    else:
        raise ValueError(f"verification run must be 'optimum' or 'centre', got {which!r}")
    write_cycle_schedule(params, waveform, warmup_cycles + cycles, out)


def write_cycle_schedule(params: np.ndarray, waveform: dict, cycles: int, out: str | Path) -> None:
    """The schedule of the cycle ``params`` (shape (p,), the parameterisation's order) repeated ``cycles`` times."""
    schedule = build_schedule(np.tile(np.asarray(params, dtype=float), (cycles, 1)), waveform["parameterisation"],
                              waveform["initial_temperature_C"])
    write_json_atomic(out, schedule.to_json_dict(), indent=None, sort_keys=False)


def verified_objective(features: Features, objective: Objective) -> MeasuredCycle:
    """The measured displacement and ``F`` of a periodic verification run, after its warm-up."""
    dx = features.dx_percent[features.warmup_cycles:]
    params = features.cycle_params[:1]
    return MeasuredCycle(dx_verified_percent=float(dx.mean()), dx_verified_per_cycle=dx.tolist(),
                         F_verified=float(objective(dx.mean(), params)[0]),
                         t_cycle_h=float(objective.t_cycle_h(params)[0]))


def write_verification(optimum_path: str, optimum_features: str, objective: Objective, out: str | Path,
                       centre_features: str | None = None,
                       acquisitions: list[tuple[str, str]] = ()) -> Verification:
    """Put the simulated (verified) displacement beside the predicted one; write ``verify.json``.

    ``objective`` scores the verified displacement (the run's lambda, from its config);
    ``acquisitions`` pairs each acquisition's proposal (``acquisitions/acqNN.json``) with its features.
    """
    opt = Optimum.read(optimum_path)
    o = VerifiedOptimum.of(opt, verified_objective(read_features(optimum_features), objective))
    centre = (None if centre_features is None else
              VerifiedCentre.of(opt.centre_F_pred, verified_objective(read_features(centre_features), objective)))
    acquired = [VerifiedAcquisition.of(Acquisition.read(proposal), verified_objective(read_features(f), objective))
                for proposal, f in acquisitions]
    doc = Verification(o, centre, acquired)
    doc.write(out)
    log.info("verified optimum: dx %.4f %%BL (predicted %.4f), F %.4f (predicted %.4f)", o.dx_verified_percent,
             o.dx_pred_percent, o.F_verified, o.F_pred)
    for a in acquired:
        log.info("verified acquisition %s: F %.4f (GP %.4f +- %.4f)", {k: round(v, 4) for k, v in a.params.items()},
                 a.F_verified, a.F_mean, a.F_sd)
    return doc


def progress_line(run: str, iteration: int, iterations: int, notes: list[str], verifications: list[str],
                  total_simulations: int) -> str:
    """One console line on the loop's progress after iteration ``iteration`` is verified.

    Parameters
    ----------
    run : str
        The run's name.
    iteration, iterations : int
        The iteration just verified (0-based) and how many the run has.
    notes : list of str
        Provenance notes (``records/{sim}.json``) of every simulation of iterations ``0..iteration``.
    verifications : list of str
        ``verify.json`` of iterations ``0..iteration``.
    total_simulations : int
        Simulations the whole run plans (sampled and verification, every iteration).

    Returns
    -------
    str
        E.g. ``run main iteration 2/4: 41/53 simulations done (41 cache hits), best verified F 0.4667
        (iteration 2)``.
    """
    hits = sum(bool(read_json(p)["cache_hit"]) for p in notes)
    best_F, best_k = -np.inf, None
    for path in verifications:
        F = Verification.read(path).best_F
        if F > best_F:
            best_F, best_k = F, int(Path(path).parent.name.removeprefix("iter"))
    best = f"best verified F {best_F:.4f} (iteration {best_k})" if best_k is not None else "no verified optimum yet"
    return (f"run {run} iteration {iteration + 1}/{iterations}: {len(notes)}/{total_simulations} simulations done "
            f"({hits} cache hits), {best}")
