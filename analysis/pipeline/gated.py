"""The optimisation loop with Gamma-gated sampling (``sampling.stop_at_gamma``; the dissertation's figure 2-4).

Each iteration runs the workflow's steps (:mod:`analysis.pipeline.steps`) in the rules'
order: box, sampling plan, simulations, model, optimum, periodic verification.
The difference is in the training simulations. With ``model.estimator: rls``
the chained model is adaptive (:mod:`analysis.model.adaptive`): it is carried from
one iteration to the next, rebased onto the nominal gait it predicts for
the new box centre (``model.rebase``: exact, zeroth as eq. 2.8, or none), and
every training simulation updates it in plan order. With
``sampling.stop_at_gamma`` set, an iteration plans no further training
simulation once the online Gamma (eq. 2.6, restarted at the
iteration's start) of *both* local models reaches the threshold, after at
least ``sampling.gate_min_cycles`` training cycles. The held-out test
simulations and the verification runs are simulated as without the gate.

Determinism and resume: the plan is fixed by the seed (:mod:`analysis.cycle.plan`),
the simulations are taken in plan order, each is one cache entry
(:func:`analysis.pipeline.steps.simulate.simulation_job`, the workflow's own job), and the gate
depends only on the records, so a rerun in the same folder after a kill
replays the same stream through the cache (hits) and stops at the same
simulation. Every file is written atomically; ``iter<k>/gate.json`` records
the decision: the simulations used, the online Gammas after each and the cycles.

``python -m analysis gated-loop`` runs it (README, "Gamma-gated sampling").
"""

from __future__ import annotations

import copy
import logging
from pathlib import Path

import numpy as np

from analysis.cycle.box import Box
from analysis.cycle.plan import simulation_ids
from analysis.features.extract import read_features
from analysis.model.chained import chained_model_from_config, rebase_chained
from analysis.model.data import PhaseSamples
from analysis.model.io import describe, save_model
from analysis.model.metrics import evaluate_model
from analysis.optimise.objective import Objective
from analysis.pipeline.steps.box import write_iteration_box
from analysis.pipeline.steps.fit import fit_iteration
from analysis.pipeline.steps.optimise import write_optimum
from analysis.pipeline.steps.sample import write_samples
from analysis.pipeline.steps.simulate import simulation_job, write_plant_settings
from analysis.pipeline.steps.verify import write_periodic_schedule, write_verification
from fea.core.atomic import read_json, write_json_atomic

__all__ = ["GateError", "RLS_MODEL_KEYS", "GATE_KEYS", "loop_settings", "run_gated_loop"]

log = logging.getLogger(__name__)


RLS_MODEL_KEYS = ("estimator", "lambda_rls", "lambda_gamma", "initial_covariance", "rebase", "rls_samples_per_cycle")
"""The ``model`` keys that only the adaptive estimator reads (and ``estimator`` itself)."""
GATE_KEYS = ("stop_at_gamma", "gate_min_cycles")
"""The ``sampling`` keys that only the gate reads."""


def loop_settings(run: dict) -> dict:
    """The sections of a resolved run config that the loop's results depend on, for a cache key.

    The plant and its settings, ``waveform``, ``sampling``, ``features``, ``model`` and ``optimisation``
    (not the seed, the run's name, the cache or other plants' sections), without the keys that do not
    act: :data:`RLS_MODEL_KEYS` when ``model.estimator`` is batch, :data:`GATE_KEYS` when
    ``sampling.stop_at_gamma`` is null. So the key of a batch loop is that of the config before these
    settings existed, and adding an adaptive-only setting does not invalidate stored batch results.
    """
    out = {k: copy.deepcopy(run[k]) for k in ("plant", run["plant"], "waveform", "sampling", "features", "model",
                                              "optimisation")}
    if out["model"].get("estimator", "batch") == "batch":
        for k in RLS_MODEL_KEYS:
            out["model"].pop(k, None)
    if out["sampling"].get("stop_at_gamma") is None:
        for k in GATE_KEYS:
            out["sampling"].pop(k, None)
    return out


class GateError(RuntimeError):
    """A simulation of the gated loop failed; the message names it and the simulator's exit code."""


def _simulate(run: dict, folder: Path, sim: str, settings: Path, samples: Path | None = None,
              schedule: Path | None = None) -> Path:
    """One simulation job (the workflow's), returning its features path."""
    f = run["features"]
    schedule = schedule if schedule is not None else folder / "schedules" / f"{sim}.json"
    for sub in ("schedules", "records", "features"):
        (folder / sub).mkdir(parents=True, exist_ok=True)
    features = folder / "features" / f"{sim}.h5"
    code = simulation_job(schedule, plant=run["plant"], settings=settings, cache=run["cache_dir"],
                          record=folder / "records" / f"{sim}.h5", note=folder / "records" / f"{sim}.json",
                          features=features, sim_id=sim, warmup_cycles=run["sampling"]["warmup_cycles"],
                          samples=samples, cutoff_harmonics=f["cutoff_harmonics"], filter_order=f["filter_order"],
                          phase=f["phase"], phaser_order=f["phaser_order"])
    if code != 0:
        raise GateError(f"simulation {folder.name}/{sim} failed with exit code {code} (see its log)")
    return features


def _fit_rls(model, train: list[str], it: Path, k: int, run: dict, box: Box) -> tuple[object, dict]:
    """Stream the iteration's training simulations into the adaptive ``model``, gated; returns it and the gate."""
    s = run["sampling"]
    threshold, min_cycles = s["stop_at_gamma"], s["gate_min_cycles"]
    if model is None:
        model = chained_model_from_config(run["model"])
    elif run["model"]["rebase"] != "none":
        rebase_chained(model, box.centre, run["waveform"]["parameterisation"],
                       run["waveform"]["initial_temperature_C"], run["model"]["rebase"])
    gate = {"threshold": threshold, "min_cycles": min_cycles, "planned": [Path(p).stem for p in train],
            "simulated": [], "gamma_actuator": [], "gamma_locomotion": [], "cycles": 0, "stopped_early": False}
    settings = it.parent / "plant_settings.yaml"
    for sim in gate["planned"]:
        path = _simulate(run, it, sim, settings, samples=it / "samples.json")
        samples = PhaseSamples.from_features([read_features(path)])
        if not hasattr(model, "limit_cycle_"):
            model.fit(samples)
        else:
            if not gate["simulated"]:
                model.actuator_.reset_gamma()
                model.locomotion_.reset_gamma()
            model.partial_fit(samples)
        gate["simulated"].append(sim)
        gate["cycles"] += int(len(np.unique(samples.group)))
        g = (model.actuator_.online_gamma_, model.locomotion_.online_gamma_)
        gate["gamma_actuator"].append(g[0])
        gate["gamma_locomotion"].append(g[1])
        log.info("iteration %d %s: online Gamma r_dot %.3f, xi %.3f after %d cycles", k, sim, g[0], g[1],
                 gate["cycles"])
        if threshold is not None and gate["cycles"] >= min_cycles and min(g) >= threshold:
            gate["stopped_early"] = len(gate["simulated"]) < len(gate["planned"])
            break
    return model, gate


def _score(model, test: list[str], model_config: dict, out_model: Path, out_metrics: Path, gate: dict) -> None:
    metrics = evaluate_model(model, [read_features(p) for p in test], n_bins=model_config["phase_bins"])
    metrics.update({"train_simulations": len(gate["simulated"]), "train_cycles": gate["cycles"],
                    "online_gamma_r_dot": gate["gamma_actuator"][-1], "online_gamma_xi": gate["gamma_locomotion"][-1],
                    "model_params": describe(model)})
    save_model(model, out_model)
    write_json_atomic(out_metrics, metrics, indent=1)


def run_gated_loop(run: dict, folder: str | Path, iterations: int | None = None) -> list[dict]:
    """Run every iteration of a resolved run config in ``folder`` (the layout of ``results/{run}/``).

    Parameters
    ----------
    run : dict
        A resolved run config (:func:`analysis.pipeline.config.resolve_runs`); ``model.estimator`` batch runs the
        default loop (every planned simulation, a batch fit per iteration), rls the adaptive one, gated
        when ``sampling.stop_at_gamma`` is set.
    folder : str or Path
        Output folder; a rerun in it replays every simulation through the cache.
    iterations : int, optional
        Run only the first ``iterations`` of the configured iterations (default: all); the budgeted loop
        of ``benchmarks/sample_efficiency.py``.

    Returns
    -------
    list of dict
        One event per simulation in the order simulated: ``sim`` (``iter<k>/<id>``), ``kind`` (train, test
        or verify), ``record`` (its record, relative to ``folder``), ``cycles`` (all simulated cycles,
        warm-ups included), ``cumulative_cycles``, ``F`` (verification runs only, else None) and, for
        verification runs, ``params`` (the verified cycle's parameters in the box's order).
    """
    run = copy.deepcopy(run)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    s, opt, wf = run["sampling"], run["optimisation"], run["waveform"]
    objective = Objective.from_config(run)
    settings = folder / "plant_settings.yaml"
    write_plant_settings(run[run["plant"]], settings)
    sims = simulation_ids(s["train_simulations"], s["test_simulations"])
    per_sim = s["warmup_cycles"] + s["cycles_per_simulation"]
    per_verify = s["warmup_cycles"] + opt["verify_cycles"]
    events: list[dict] = []
    spent = 0
    model = None
    pooled: list[str] = []  # training features of every iteration so far (model.pool_iterations)
    n_iter = opt["iterations"] if iterations is None else int(iterations)
    if not 1 <= n_iter <= opt["iterations"]:
        raise ValueError(f"iterations must be in [1, optimisation.iterations = {opt['iterations']}], got {iterations!r}")
    for k in range(n_iter):
        it, prev = folder / f"iter{k}", folder / f"iter{k - 1}"
        write_iteration_box(wf, k, it / "box.json", previous_box=str(prev / "box.json") if k else None,
                            previous_optimum=str(prev / "optimum.json") if k else None,
                            shrink_factor=opt["shrink_factor"])
        write_samples(it / "box.json", it / "samples.json", seed=run["seed"], sampling=s, waveform=wf, iteration=k,
                      run=run["run"])
        train_all = [str(it / "features" / f"{x}.h5") for x in sims if x.startswith("train")]
        test = [str(it / "features" / f"{x}.h5") for x in sims if x.startswith("test")]
        if run["model"]["estimator"] == "rls":
            model, gate = _fit_rls(model, train_all, it, k, run, Box.from_json(it / "box.json"))
            train = [str(it / "features" / f"{x}.h5") for x in gate["simulated"]]
        else:
            for sim in sims[:len(train_all)]:
                _simulate(run, it, sim, settings, samples=it / "samples.json")
            train = train_all
            gate = {"threshold": None, "simulated": [Path(p).stem for p in train],
                    "cycles": len(train) * s["cycles_per_simulation"], "stopped_early": False}
        for x in gate["simulated"]:
            spent += per_sim
            events.append({"sim": f"iter{k}/{x}", "kind": "train", "record": f"iter{k}/records/{x}.h5",
                           "cycles": per_sim, "cumulative_cycles": spent, "F": None})
        for p in test:
            _simulate(run, it, Path(p).stem, settings, samples=it / "samples.json")
            spent += per_sim
            events.append({"sim": f"iter{k}/{Path(p).stem}", "kind": "test",
                           "record": f"iter{k}/records/{Path(p).stem}.h5", "cycles": per_sim,
                           "cumulative_cycles": spent, "F": None})
        if run["model"]["estimator"] == "rls":
            _score(model, test, run["model"], it / "model.h5", it / "metrics.json", gate)
        else:
            pooled += train
            fit_iteration(pooled if run["model"]["pool_iterations"] else train, test, run["model"], it / "model.h5",
                          it / "metrics.json")
        write_json_atomic(it / "gate.json", gate, indent=1)
        write_optimum(str(it / "model.h5"), str(it / "box.json"), train, test, opt, objective,
                      wf["initial_temperature_C"], run["seed"], k, it / "optimum.json")
        checks = ["optimum", "centre"] if k == 0 else ["optimum"]
        for which in checks:
            schedule = it / "schedules" / f"{which}.json"
            schedule.parent.mkdir(parents=True, exist_ok=True)
            write_periodic_schedule(which, str(it / ("optimum.json" if which == "optimum" else "box.json")), wf,
                                    s["warmup_cycles"], opt["verify_cycles"], schedule)
            _simulate(run, it, which, settings, schedule=schedule)
        doc = write_verification(str(it / "optimum.json"), str(it / "features" / "optimum.h5"), objective,
                                 it / "verify.json",
                                 centre_features=str(it / "features" / "centre.h5") if k == 0 else None)
        box = Box.from_json(it / "box.json")
        for which in checks:
            spent += per_verify
            params = [doc[which]["params"][n] for n in box.names] if which == "optimum" else box.centre.tolist()
            events.append({"sim": f"iter{k}/{which}", "kind": "verify", "record": f"iter{k}/records/{which}.h5",
                           "cycles": per_verify, "cumulative_cycles": spent, "F": doc[which]["F_verified"],
                           "params": params})
        log.info("iteration %d: %d training simulations (%s), %d cycles so far, verified F %.4f", k,
                 len(gate["simulated"]), "gated" if gate.get("stopped_early") else "all", spent,
                 doc["optimum"]["F_verified"])
    write_json_atomic(folder / "events.json", {"events": events, "cycles": spent,
                                               "final_F_verified": read_json(folder / f"iter{k}" / "verify.json")
                                               ["optimum"]["F_verified"]}, indent=1)
    return events
