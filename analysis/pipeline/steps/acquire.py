"""The acquire rule's step: the next cycle to verify, by expected improvement on the verified cycles so far."""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np

from analysis.cycle.box import Box
from analysis.features.extract import read_features
from analysis.model.io import load_model
from analysis.optimise.acquisition import ResidualGP, propose
from analysis.optimise.objective import Objective
from analysis.optimise.slsqp import CycleObjective
from analysis.optimise.trust_region import trust_bounds, trust_length
from analysis.pipeline.steps.verify import verified_objective, write_cycle_schedule
from analysis.report.results import Acquisition

__all__ = ["PRIORS", "REGIONS", "verified_points", "sampled_points", "write_acquisition"]

#: the acquisitions' prior means: the model's F, the model's F scaled to the verified F, or zero
PRIORS = ("model", "scaled_model", "none")

#: where an acquisition is looked for: the whole box, or a trust region around the incumbent
REGIONS = ("box", "trust_region")

log = logging.getLogger(__name__)


def verified_points(features: list[str], objective: Objective) -> tuple[np.ndarray, np.ndarray]:
    """The cycle parameters (n, p) and verified ``F`` (n,) of periodic verification runs' features files."""
    params, F = [], []
    for path in features:
        f = read_features(path)
        params.append(f.cycle_params[0])
        F.append(verified_objective(f, objective).F_verified)
    return np.array(params, dtype=float), np.array(F, dtype=float)


def sampled_points(features: list[str], objective: Objective) -> tuple[np.ndarray, np.ndarray]:
    """The parameters (m, p) and measured ``F`` (m,) of every cycle after the warm-up of sampled (training or
    test) simulations' features files: each cycle's own displacement scored with its own cycle time."""
    params, F = [], []
    for path in features:
        f = read_features(path)
        cycles = f.cycle_params[f.warmup_cycles:]
        params.append(cycles)
        F.append(objective(f.dx_percent[f.warmup_cycles:], cycles))
    if not params:
        return np.zeros((0, 0)), np.zeros(0)
    return np.vstack(params).astype(float), np.concatenate(F).astype(float)


def _sampled_note(doc: Acquisition) -> str:
    """How the sampled cycles entered the process, for the log line."""
    if doc.sampled is None:
        return ""
    if doc.sampled_noise is None:
        return f" ({doc.sampled} sampled cycles left out: they predicted the verified ones worse)"
    return f" and {doc.sampled} sampled cycles (variance {doc.sampled_noise:.3g})"


def write_acquisition(model_path: str, box_path: str, verified: list[str], objective: Objective, prior: str,
                      prediction_cycles: int, waveform: dict, schedule_cycles: int, seed: int, out: str | Path,
                      schedule_out: str | Path, region: str = "box", pending: list[str] = (),
                      sampled: list[str] = ()) -> Acquisition:
    """Propose the next cycle of the iteration's box; write its proposal and its periodic schedule.

    Parameters
    ----------
    model_path, box_path : str
        The iteration's chained model and box.
    verified : list of str
        Features of every periodic verification run so far (any iteration); those inside the box are the
        Gaussian process's data, and the best of all is the incumbent the expected improvement is over.
    objective : Objective
    prior : {"model", "scaled_model", "none"}
        The process's prior mean: the model's predicted ``F``, that scaled and shifted to the verified
        ``F`` (:class:`analysis.optimise.acquisition.ResidualGP`, ``scale_prior``), or zero.
    prediction_cycles : int
        Cycles the model predicts per candidate (the optimiser's setting).
    waveform : dict
        The config's ``waveform`` section (parameterisation, initial temperature).
    schedule_cycles : int
        Cycles of the verification schedule (warm-up included).
    seed : int
        Seeds the process's restarts and the candidate points.
    out, schedule_out : str or Path
        ``acquisitions/acqNN.json`` and ``schedules/acqNN.json``.
    region : {"box", "trust_region"}
        Search the whole box, or the trust region around the best verified cycle in the box
        (:mod:`analysis.optimise.trust_region`; its edge follows every verified ``F`` in ``verified``'s order).
    pending : list of str
        Proposals (``acqNN.json``) of this acquisition's batch that are not simulated yet: each joins the
        process's data at its own predicted mean ``F`` (the kriging believer), so that this proposal goes
        elsewhere. They change neither the incumbent nor the trust region.
    sampled : list of str
        Features of sampled (training and test) simulations whose cycles join the process as a second,
        noisy source (:class:`analysis.optimise.acquisition.ResidualGP`); those outside the box are left out.
        They change neither the incumbent nor the trust region.

    Raises
    ------
    ValueError
        If ``prior`` or ``region`` is not one of its choices, or no verified cycle lies in the box.
    """
    if prior not in PRIORS:
        raise ValueError(f"acquisition_prior must be one of {list(PRIORS)}, got {prior!r}")
    if region not in REGIONS:
        raise ValueError(f"acquisition_region must be one of {list(REGIONS)}, got {region!r}")
    start = time.perf_counter()
    box = Box.from_json(box_path)
    params, F = verified_points(verified, objective)
    width = np.where(box.width > 0, box.width, 1.0)  # a fixed parameter (low == high) stays at z = 0
    z = (params - box.low) / width
    inside = np.all((z >= -1e-9) & (z <= 1 + 1e-9), axis=1)
    if not inside.any():
        raise ValueError(f"none of the {len(F)} verified cycles lies in the box {box.to_mapping()}")
    model_prior = None
    if prior in ("model", "scaled_model"):
        cycle_F = CycleObjective(load_model(model_path), objective, prediction_cycles, waveform["initial_temperature_C"])
        model_prior = lambda zz: cycle_F(box.low + np.atleast_2d(zz) * box.width)  # noqa: E731
    believed = [Acquisition.read(path) for path in pending]
    z_data = np.vstack([np.clip(z[inside], 0.0, 1.0)]
                       + [np.clip((np.asarray(a.x) - box.low) / width, 0.0, 1.0)[None] for a in believed])
    F_data = np.concatenate([F[inside], [a.F_mean for a in believed]])
    z_sampled = F_sampled = None
    if sampled:
        sampled_params, sampled_F = sampled_points(list(sampled), objective)
        zs = (sampled_params - box.low) / width
        keep = np.all((zs >= -1e-9) & (zs <= 1 + 1e-9), axis=1)
        if keep.any():
            z_sampled, F_sampled = np.clip(zs[keep], 0.0, 1.0), sampled_F[keep]
    gp = ResidualGP(model_prior, seed=seed, scale_prior=prior == "scaled_model").fit(z_data, F_data, z_sampled,
                                                                                      F_sampled)
    low = high = length = None
    if region == "trust_region":
        free = box.width > 0
        length = trust_length(F, int(free.sum()))
        scales = gp.length_scales_ if gp.hyperparameters_fitted_ else None  # else only the initial guess
        incumbent = np.clip(z[inside][np.argmax(F[inside])], 0.0, 1.0)
        low, high = trust_bounds(incumbent, length, scales, free)
    proposal = propose(gp, float(F.max()), seed=seed, low=low, high=high)
    x = box.low + proposal.z * box.width
    write_cycle_schedule(x, waveform, schedule_cycles, schedule_out)
    doc = Acquisition(names=list(box.names), x=x.tolist(), expected_improvement=proposal.expected_improvement,
                      F_mean=proposal.mean, F_sd=proposal.sd, F_prior=proposal.prior, best_F=proposal.best,
                      prior=prior, points=int(inside.sum()), kernel=str(gp.gp_.kernel_),
                      wall_time_s=time.perf_counter() - start, trust_length=length,
                      believed=len(believed) if believed else None,
                      sampled=None if z_sampled is None else int(len(F_sampled)),
                      sampled_noise=None if z_sampled is None else gp.sampled_noise_)
    doc.write(out)
    log.info("acquisition %s: expected improvement %.3g over F %.4f; GP F %.4f +- %.4f (prior %.4f) from %d "
             "verified cycles%s; kernel %s; trust region edge %s", {k: round(v, 4) for k, v in doc.params.items()},
             doc.expected_improvement, doc.best_F, doc.F_mean, doc.F_sd, doc.F_prior, doc.points,
             _sampled_note(doc),
             doc.kernel, "none (the box)" if length is None else f"{length:.4g}")
    return doc
