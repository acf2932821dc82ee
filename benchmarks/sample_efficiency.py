"""Sample-efficiency benchmark: the model-based loop against black-box optimisers.

Every method gets the same budget of simulated cycles and is charged for every
cycle it simulates (warm-up, training, test and verification cycles). Every
simulation goes through the package CLIs (``python -m fea simulate`` and
``python -m analysis features``, called in-process with the flags the workflow's
rules pass) and one shared HDF5 cache, and every method's result is the same
``F = dx - lambda t_cycle`` measured by the workflow's periodic verification:
a schedule of ``warmup_cycles + verify_cycles`` repeats of one cycle written by
:func:`analysis.pipeline.steps.verify.write_periodic_schedule`, scored by the verification's
own function (:func:`analysis.pipeline.steps._verified`, which
:func:`analysis.pipeline.steps.verify.write_verification` calls).

Methods (``--methods``):

``loop``
    The project's default loop, step for step as the workflow's rules run it
    (box, samples, simulate, fit, optimise, periodic schedule, verify: the
    :mod:`analysis.pipeline.steps` functions the rule scripts call, run by
    :func:`analysis.pipeline.gated.run_gated_loop`), with the default config and the
    benchmark seed. It is charged what it simulates: per
    iteration ``(train + test) x (warmup + cycles_per_simulation)`` sampled
    cycles and ``warmup + verify_cycles`` per verification run (the optimum, and
    at iteration 0 the box centre too). Its best verified F is known only after
    each verification. With the default config the four iterations cost
    140, 276, 412 and 548 cycles.
``random``
    Uniform points in the full box, each one periodic verification run.
``bo``
    GP Bayesian optimisation, the ``bayesian-optimization`` package (scikit-learn's
    GP, its default acquisition and 5 random initial points), on the unit cube.
``tpe``, ``cmaes``
    Optuna's TPE sampler and its CMA-ES sampler (with the ``cmaes`` package), both
    with their defaults, on the unit cube.

The peers see the full box scaled to the unit cube (an isotropic GP kernel and
CMA-ES's single step size need commensurate coordinates); each proposal is
one periodic verification run, ``warmup + verify_cycles`` cycles.

The true optimum ``F*`` of the plant (here the swimmer) comes from a dense grid
over the full box, refined by SLSQP on the simulator from the best few grid
points (:func:`true_optimum`); it is stored in ``true_optimum.json`` and
reused while the run config and the search settings are unchanged.
Regret = ``F* - F``.

Resumable: each (method, seed) writes ``trace.json`` when it has finished, and
a rerun skips finished ones (``--rerun`` recomputes them: every simulation is
then a cache hit). Outputs are written atomically (:mod:`fea.core.atomic`).

Run (2 worker processes; the peers need ``pip install -e '.[bench]'``)::

    python benchmarks/sample_efficiency.py --jobs 2 --figure docs/figures/sample_efficiency_swimmer.png

(outputs in ``results/sample_efficiency/swimmer/``, the cache in ``results/sample_efficiency/cache``).

``--plant crawler`` selects the FE crawler (``fea/plants/crawler.py``) with 3 seeds, a budget of 300
cycles and no true optimum (no dense grid of FE simulations; no regret); add ``--configfile`` with a
smaller loop if 300 cycles should pay for more than its first two iterations. A plant that is not in
the plant registry stops the script with a message naming it and the plants there are.
"""

from __future__ import annotations

import os

# one thread per worker process: --jobs processes share the cores, and BLAS threads would make the
# GP fits of the BO peer compete with the other worker (set before numpy is imported)
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import copy  # noqa: E402
import hashlib  # noqa: E402
import importlib.util  # noqa: E402
import json  # noqa: E402
import logging  # noqa: E402
import platform  # noqa: E402
import shutil  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from concurrent.futures import ProcessPoolExecutor, as_completed  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from multiprocessing import get_context  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Callable  # noqa: E402

import numpy as np  # noqa: E402

from analysis.cycle.box import Box  # noqa: E402
from analysis.cycle.waveforms import build_schedule  # noqa: E402
from analysis.features.extract import extract_features, read_features  # noqa: E402
from analysis.optimise.objective import Objective  # noqa: E402
from analysis.pipeline.cli import main as analysis_cli  # noqa: E402
from analysis.pipeline.config import full_box, load_config_files, resolve_runs  # noqa: E402
from analysis.pipeline.gated import loop_settings, run_gated_loop  # noqa: E402
from analysis.pipeline.steps.simulate import write_plant_settings  # noqa: E402
from analysis.pipeline.steps.verify import (
    verified_objective,  # noqa: E402
    write_periodic_schedule,
)
from fea.cache import simulate_cached  # noqa: E402
from fea.cli import main as fea_cli  # noqa: E402
from fea.core.atomic import atomic_path, read_json, write_json_atomic, write_text_atomic  # noqa: E402
from fea.core.record import read_record  # noqa: E402
from fea.plants.registry import PLANTS  # noqa: E402

__all__ = ["METHODS", "PEER_PACKAGES", "PLANT_DEFAULTS", "BudgetExhausted", "Bench", "load_bench",
           "missing_packages", "PeriodicEvaluator", "periodic_F", "loop_cost", "run_loop", "run_random",
           "run_bo", "run_tpe", "run_cmaes", "run_method", "record_cycles", "best_curve", "true_optimum",
           "summarise", "plot", "render_table", "main"]

log = logging.getLogger("sample_efficiency")

REPO = Path(__file__).resolve().parents[1]
METHODS = ("loop", "random", "bo", "tpe", "cmaes")
LABELS = {"loop": "model-based loop (default)", "random": "random search", "bo": "GP Bayesian optimisation",
          "tpe": "Optuna TPE", "cmaes": "Optuna CMA-ES"}
#: the import names each peer needs (the ``bench`` extra of pyproject.toml installs them)
PEER_PACKAGES = {"bo": ("bayes_opt",), "tpe": ("optuna",), "cmaes": ("optuna", "cmaes")}
#: seeds and budget (cycles) per plant; the crawler's simulations cost about a minute each, not milliseconds
PLANT_DEFAULTS = {"swimmer": {"seeds": 10, "budget": 550, "grid_points": 11},
                  "crawler": {"seeds": 3, "budget": 300, "grid_points": 0}}  # no dense grid of FE runs
TABLE_BUDGETS = (150, 300, 550)
FORMAT = "gelcrawl-sample-efficiency/1"


class BudgetExhausted(RuntimeError):
    """A method asked for a simulation its remaining budget of cycles cannot pay for."""


# --- the benchmark's run config and the shared simulation path ----------------------------------------------


@dataclass(frozen=True)
class Bench:
    """One benchmark setting: the resolved run config, the output folder and the shared cache.

    Parameters
    ----------
    run : dict
        A resolved run config (:func:`analysis.pipeline.config.resolve_runs`); its ``seed`` is replaced per task.
    out : Path
        Output folder of this plant (traces, ``true_optimum.json``, ``results.json``).
    cache : Path
        The simulation cache every method shares.
    """

    run: dict
    out: Path
    cache: Path

    @property
    def plant(self) -> str:
        return self.run["plant"]

    @property
    def objective(self) -> Objective:
        return Objective.from_config(self.run)

    @property
    def box(self) -> Box:
        """The full box, the peers' search space and the loop's iteration-0 box (default config)."""
        return full_box(self.run["waveform"])

    @property
    def warmup(self) -> int:
        return int(self.run["sampling"]["warmup_cycles"])

    @property
    def verify_cycles(self) -> int:
        return int(self.run["optimisation"]["verify_cycles"])

    @property
    def eval_cycles(self) -> int:
        """Cycles of one periodic verification run: the warm-up and ``verify_cycles``."""
        return self.warmup + self.verify_cycles

    @property
    def settings_path(self) -> Path:
        return self.out / "plant_settings.yaml"

    def key(self) -> str:
        """SHA-256 of what the results depend on, :func:`analysis.pipeline.gated.loop_settings` (the plant, its
        settings, the waveform, sampling, features, model and optimisation sections, without the
        adaptive model's and the gate's keys while they do not act; not the seed, the run's name, the
        cache or other plants' sections): traces and ``F*`` of another setting are not reused, and a
        new adaptive-only setting leaves the key of the default (batch) loop as it was."""
        return hashlib.sha256(json.dumps(loop_settings(self.run), sort_keys=True).encode()).hexdigest()


def load_bench(plant: str, out: str | Path, cache: str | Path, configfiles: tuple[str, ...] = ()) -> Bench:
    """The benchmark's setting: ``config/config.yaml`` (the crawler's; with ``config/swimmer.yaml`` for the
    swimmer) plus ``configfiles``, with ``plant`` selected.

    Raises
    ------
    SystemExit
        If ``plant`` is not in the plant registry, with a message naming the missing plant and the
        plants there are.
    """
    if plant not in PLANTS:
        raise SystemExit(f"--plant {plant}: there is no {plant!r} plant in the plant registry "
                         f"(fea/plants/registry.py has {sorted(PLANTS)}); the {plant} benchmark runs once the "
                         f"{plant} plant is registered there")
    plant_file = [REPO / "config" / "swimmer.yaml"] if plant == "swimmer" else []
    config = load_config_files([REPO / "config" / "config.yaml", *plant_file, *configfiles])
    config["plant"] = plant
    config["cache_dir"] = str(cache)
    config["runs"] = {"main": {}}
    config["active_runs"] = []
    run = resolve_runs(config)["main"]
    bench = Bench(run, Path(out) / plant, Path(cache))
    bench.out.mkdir(parents=True, exist_ok=True)
    write_plant_settings(run[plant], bench.settings_path)
    return bench


def missing_packages(method: str) -> list[str]:
    """The import names ``method`` needs that are not installed (none for ``loop`` and ``random``)."""
    return [m for m in PEER_PACKAGES.get(method, ()) if importlib.util.find_spec(m) is None]


def _feature_flags(run: dict) -> list[str]:
    """The ``python -m analysis features`` flags of the workflow's simulate rules (``_features_cmd``)."""
    f = run["features"]
    return ["--warmup-cycles", str(run["sampling"]["warmup_cycles"]), "--cutoff-harmonics", str(f["cutoff_harmonics"]),
            "--filter-order", str(f["filter_order"]), "--phase", f["phase"], "--phaser-order", str(f["phaser_order"])]


def _simulate(bench: Bench, settings: Path, schedule: Path, folder: Path, sim: str) -> None:
    """Simulate ``schedule`` and extract its features as the simulate rules do (the two CLIs, in-process).

    Writes ``folder/records/{sim}.h5`` (a copy of the cache entry), ``records/{sim}.json``
    (provenance: key, cache hit, wall time) and ``features/{sim}.h5``.
    """
    record, note, features = (folder / "records" / f"{sim}.h5", folder / "records" / f"{sim}.json",
                              folder / "features" / f"{sim}.h5")
    for p in (record, features):
        p.parent.mkdir(parents=True, exist_ok=True)
    rc = fea_cli(["simulate", "--plant", bench.plant, "--settings", str(settings), "--schedule", str(schedule),
                  "--out", str(record), "--cache", str(bench.cache), "--provenance", str(note)])
    if rc != 0:
        raise RuntimeError(f"python -m fea simulate failed (exit {rc}) on {schedule}")
    rc = analysis_cli(["features", "--record", str(record), "--out", str(features), "--sim-id", sim,
                       *_feature_flags(bench.run)])
    if rc != 0:
        raise RuntimeError(f"python -m analysis features failed (exit {rc}) on {record}")


def record_cycles(path: str | Path) -> int:
    """Cycles simulated in the record at ``path`` (the length of its ``cycle_start_s``)."""
    return int(read_record(path).cycle_start_s.shape[0])


# --- the peers: one periodic verification per proposal ----------------------------------------------------------


class PeriodicEvaluator:
    """``F`` of a cycle by the workflow's periodic verification, charged to a budget of cycles.

    Each call writes ``evals/eval{i}.json`` (the candidate, ``x`` in the box's units), its periodic
    schedule (:func:`analysis.pipeline.steps.verify.write_periodic_schedule`), simulates it through the cache and
    scores it with the verification's function, and appends an event to :attr:`events`.

    Parameters
    ----------
    bench : Bench
    folder : Path
        The task's folder.
    budget : int
        Cycles this method may simulate.
    """

    def __init__(self, bench: Bench, folder: Path, budget: int):
        self.bench, self.folder, self.budget = bench, Path(folder), int(budget)
        self.events: list[dict] = []
        self.spent = 0

    @property
    def affordable(self) -> int:
        """How many more evaluations the remaining budget pays for."""
        return (self.budget - self.spent) // self.bench.eval_cycles

    def __call__(self, params: np.ndarray) -> float:
        b = self.bench
        cost = b.eval_cycles
        if self.spent + cost > self.budget:
            raise BudgetExhausted(f"evaluation {len(self.events)} needs {cost} cycles; {self.budget - self.spent} "
                                  f"of {self.budget} are left")
        params = np.clip(np.asarray(params, dtype=float), b.box.low, b.box.high)
        sim = f"eval{len(self.events):04d}"
        candidate = self.folder / "evals" / f"{sim}.json"
        write_json_atomic(candidate, {"x": params.tolist(), "params": dict(zip(b.box.names, params.tolist()))})
        schedule = self.folder / "schedules" / f"{sim}.json"
        write_periodic_schedule("optimum", str(candidate), b.run["waveform"], b.warmup, b.verify_cycles, schedule)
        _simulate(b, b.settings_path, schedule, self.folder, sim)
        F = verified_objective(read_features(self.folder / "features" / f"{sim}.h5"), b.objective)["F_verified"]
        self.spent += cost
        self.events.append({"sim": sim, "kind": "verify", "record": f"records/{sim}.h5", "cycles": cost,
                            "cumulative_cycles": self.spent, "F": F, "params": params.tolist()})
        return F


def periodic_F(bench: Bench, params: np.ndarray) -> float:
    """The verified ``F`` of ``params`` in memory (no files, no cache): the true-optimum search's objective.

    The same schedule as :func:`analysis.pipeline.steps.verify.write_periodic_schedule`, the same simulator, features
    and score; ``tests/benchmarks`` checks that it equals :class:`PeriodicEvaluator`'s value.
    """
    b = bench
    schedule = build_schedule(np.tile(np.asarray(params, dtype=float), (b.eval_cycles, 1)),
                              b.run["waveform"]["parameterisation"], b.run["waveform"]["initial_temperature_C"])
    record, _ = simulate_cached(b.plant, b.run[b.plant], schedule, None)
    f = b.run["features"]
    features = extract_features(record, warmup_cycles=b.warmup, cutoff_harmonics=f["cutoff_harmonics"],
                                filter_order=f["filter_order"], phase=f["phase"], phaser_order=f["phaser_order"])
    return verified_objective(features, b.objective)["F_verified"]


def _to_box(bench: Bench, u) -> np.ndarray:
    box = bench.box
    return box.low + np.clip(np.asarray(u, dtype=float), 0.0, 1.0) * box.width


def run_random(ev: PeriodicEvaluator, seed: int) -> None:
    """Random search: uniform points in the full box until the budget is spent.

    Parameters
    ----------
    ev : PeriodicEvaluator
        Scores (and charges) each point; every peer runs as many evaluations as ``ev`` affords.
    seed : int
        Seeds ``numpy.random.default_rng([seed, 1])``.
    """
    rng = np.random.default_rng([int(seed), 1])
    while ev.affordable:
        ev(_to_box(ev.bench, rng.uniform(size=len(ev.bench.box.names))))


def run_bo(ev: PeriodicEvaluator, seed: int) -> None:
    """GP Bayesian optimisation: ``bayes_opt.BayesianOptimization`` on the unit cube.

    Its default GP (scikit-learn, Matern 5/2) and acquisition (UCB), 5 random initial points, then one
    suggestion per evaluation; ``seed`` is its ``random_state``. See :func:`run_random` for ``ev``.
    """
    from bayes_opt import BayesianOptimization

    names = ev.bench.box.names
    n = ev.affordable
    opt = BayesianOptimization(f=lambda **u: ev(_to_box(ev.bench, [u[k] for k in names])),
                               pbounds={k: (0.0, 1.0) for k in names}, random_state=int(seed), verbose=0,
                               allow_duplicate_points=True)
    opt.maximize(init_points=min(5, n), n_iter=max(n - 5, 0))


def _optuna(ev: PeriodicEvaluator, sampler) -> None:
    """One Optuna study maximising ``F`` on the unit cube with ``sampler``, as many trials as ``ev`` affords."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    names = ev.bench.box.names
    study = optuna.create_study(direction="maximize", sampler=sampler)
    study.optimize(lambda t: ev(_to_box(ev.bench, [t.suggest_float(k, 0.0, 1.0) for k in names])),
                   n_trials=ev.affordable)


def run_tpe(ev: PeriodicEvaluator, seed: int) -> None:
    """Optuna's ``TPESampler(seed=seed)`` with its defaults (see :func:`run_random` for ``ev``)."""
    import optuna

    _optuna(ev, optuna.samplers.TPESampler(seed=int(seed)))


def run_cmaes(ev: PeriodicEvaluator, seed: int) -> None:
    """Optuna's ``CmaEsSampler(seed=seed)`` with its defaults (it needs the ``cmaes`` package; see
    :func:`run_random` for ``ev``)."""
    import optuna

    _optuna(ev, optuna.samplers.CmaEsSampler(seed=int(seed)))


# --- the model-based loop ---------------------------------------------------------------------------------------


def loop_cost(run: dict) -> list[int]:
    """Cycles the loop simulates in each iteration (sampled simulations, then the verification runs).

    Parameters
    ----------
    run : dict
        A resolved run config.

    Returns
    -------
    list of int
        One entry per configured iteration; ``[140, 136, 136, 136]`` for the default config.
    """
    s = run["sampling"]
    sampled = (s["train_simulations"] + s["test_simulations"]) * (s["warmup_cycles"] + s["cycles_per_simulation"])
    verify = s["warmup_cycles"] + run["optimisation"]["verify_cycles"]
    return [sampled + verify * len(_verification_sims(k)) for k in range(run["optimisation"]["iterations"])]


def _verification_sims(k: int) -> list[str]:
    # as verification_sims in workflow/rules/common.smk: the optimum, and at iteration 0 the box centre
    return ["optimum", "centre"] if k == 0 else ["optimum"]


def run_loop(bench: Bench, seed: int, budget: int, folder: Path) -> list[dict]:
    """Run the default loop with ``seed`` in ``folder`` (the layout of ``results/{run}/``) and return its events.

    It runs as many of its configured iterations as the budget pays for in full, through
    :func:`analysis.pipeline.gated.run_gated_loop` (the steps the workflow's rule scripts call, in the rules'
    order; with the default ``model.estimator: batch`` every planned simulation and one batch fit per
    iteration).

    Parameters
    ----------
    bench : Bench
    seed : int
        The run seed (the sampling plan's and the optimiser's).
    budget : int
        Cycles the loop may simulate.
    folder : Path
        Where its files go.

    Returns
    -------
    list of dict
        One event per simulation in the order simulated: ``sim``, ``kind`` (train, test or verify),
        ``record`` (relative to ``folder``), ``cycles``, ``cumulative_cycles``, ``F`` (verification
        runs only, else None) and, for verification runs, ``params``.

    Raises
    ------
    BudgetExhausted
        If the budget does not pay for iteration 0.
    """
    run = copy.deepcopy(bench.run)
    run["seed"] = int(seed)
    costs = np.cumsum(loop_cost(run))
    iterations = int(np.sum(costs <= budget))
    if iterations == 0:
        raise BudgetExhausted(f"the loop's iteration 0 costs {costs[0]} cycles; the budget is {budget}")
    if iterations < run["optimisation"]["iterations"]:
        log.info("loop seed %d: the budget %d pays for %d of %d iterations", seed, budget, iterations,
                 run["optimisation"]["iterations"])
    return run_gated_loop(run, folder, iterations=iterations)


PEERS: dict[str, Callable[[PeriodicEvaluator, int], None]] = {
    "random": run_random, "bo": run_bo, "tpe": run_tpe, "cmaes": run_cmaes}


def run_method(bench: Bench, method: str, seed: int, budget: int, rerun: bool = False) -> dict:
    """Run one method with one seed (or reuse its finished trace) and write ``trace.json``.

    Parameters
    ----------
    bench : Bench
    method : str
        One of :data:`METHODS`.
    seed : int
    budget : int
        Cycles the method may simulate.
    rerun : bool
        Recompute a finished trace (through the cache) instead of reusing it.

    Returns
    -------
    dict
        ``method``, ``seed``, ``budget``, ``events`` (every simulation: record, cycles charged, cumulative
        cycles, verified F or None), ``cycles_charged``, ``wall_time_s``, ``cache_hits``, ``simulations``.
    """
    folder = bench.out / method / f"seed{seed}"
    trace = folder / "trace.json"
    key = bench.key()
    if trace.exists() and not rerun:
        doc = read_json(trace)
        if doc.get("key") == key and doc.get("budget") == budget and doc.get("format") == FORMAT:
            log.info("%s seed %d: reusing %s", method, seed, trace)
            return doc
    if folder.exists():  # an unfinished or outdated task: start again (its simulations are in the cache)
        shutil.rmtree(folder)
    folder.mkdir(parents=True)
    start = time.perf_counter()
    if method == "loop":
        events = run_loop(bench, seed, budget, folder)
    else:
        missing = missing_packages(method)
        if missing:
            raise RuntimeError(f"method {method} needs {missing}: pip install -e '.[bench]'")
        ev = PeriodicEvaluator(bench, folder, budget)
        PEERS[method](ev, seed)
        events = ev.events
    wall = time.perf_counter() - start
    notes = [read_json(folder / e["record"].replace(".h5", ".json")) for e in events]
    doc = {"format": FORMAT, "key": key, "method": method, "seed": int(seed), "budget": int(budget),
           "plant": bench.plant, "events": events, "cycles_charged": int(sum(e["cycles"] for e in events)),
           "simulations": len(events), "cache_hits": int(sum(bool(n["cache_hit"]) for n in notes)),
           "wall_time_s": wall}
    write_json_atomic(trace, doc, indent=1)
    log.info("%s seed %d: %d simulations, %d cycles, best F %.4f, %.1f s (%d cache hits)", method, seed,
             len(events), doc["cycles_charged"], max(e["F"] for e in events if e["F"] is not None), wall,
             doc["cache_hits"])
    return doc


def _task(args: tuple) -> dict:
    """Worker entry point: one (method, seed) task, logged to ``<out>/logs/<method>_seed<k>.log``."""
    plant, out, cache, configfiles, method, seed, budget, rerun = args
    bench = load_bench(plant, out, cache, configfiles)
    log_path = bench.out / "logs" / f"{method}_seed{seed}.log"
    log_path.parent.mkdir(parents=True, exist_ok=True)
    logging.basicConfig(filename=log_path, filemode="w", level=logging.INFO, force=True,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    logging.captureWarnings(True)
    return run_method(bench, method, seed, budget, rerun)


# --- the true optimum ---------------------------------------------------------------------------------------------


def _grid_chunk(args: tuple) -> list[float]:
    plant, out, cache, configfiles, points = args
    bench = load_bench(plant, out, cache, configfiles)
    return [periodic_F(bench, p) for p in points]


def true_optimum(bench: Bench, configfiles: tuple[str, ...] = (), grid_points: int = 11, refine: int = 5,
                 jobs: int = 1) -> dict:
    """``F*``: the best of a dense grid over the full box, refined by SLSQP on the simulator (cached).

    Parameters
    ----------
    bench : Bench
    configfiles : tuple of str
        The extra config files of ``bench`` (for the worker processes).
    grid_points : int
        Grid points per parameter (``grid_points ** p`` simulations).
    refine : int
        SLSQP starts: the best ``refine`` grid points.
    jobs : int
        Worker processes for the grid.

    Returns
    -------
    dict
        ``F_star``, ``x_star``, the grid (points per parameter, spacing, best values) and every
        refinement (start, end, F, nfev, message); also written to ``true_optimum.json``.
    """
    from scipy.optimize import minimize

    path = bench.out / "true_optimum.json"
    key = hashlib.sha256(json.dumps([bench.key(), grid_points, refine]).encode()).hexdigest()
    if path.exists():
        doc = read_json(path)
        if doc.get("key") == key:
            log.info("true optimum: reusing %s (F* = %.6f)", path, doc["F_star"])
            return doc
    box = bench.box
    start = time.perf_counter()
    axes = [np.linspace(lo, hi, grid_points) for lo, hi in zip(box.low, box.high)]
    points = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(axes))
    chunks = np.array_split(points, max(1, 8 * jobs))
    args = [(bench.plant, bench.out.parent, bench.cache, configfiles, c) for c in chunks]
    if jobs > 1:
        with ProcessPoolExecutor(jobs, mp_context=get_context("fork")) as pool:
            F = np.concatenate([np.array(r) for r in pool.map(_grid_chunk, args)])
    else:
        F = np.concatenate([np.array(_grid_chunk(a)) for a in args])
    grid_s = time.perf_counter() - start
    order = np.argsort(-F)
    refinements = []
    for i in order[:refine]:
        u0 = (points[i] - box.low) / box.width
        # the finite-difference step (1 % of the box width) is larger than the output grid's ripple of the
        # measured F (about 1e-3 within 0.05 h of t_cycle: cycle starts fall between the 120 s samples)
        res = minimize(lambda u: -periodic_F(bench, _to_box(bench, u)), u0, method="SLSQP",
                       bounds=[(0.0, 1.0)] * len(u0), options={"ftol": 1e-10, "maxiter": 100, "eps": 1e-2})
        x = _to_box(bench, res.x)
        refinements.append({"x0": points[i].tolist(), "F0": float(F[i]), "x": x.tolist(),
                            "F": periodic_F(bench, x), "nfev": int(res.nfev), "nit": int(res.nit),
                            "success": bool(res.success), "message": str(res.message)})
        log.info("true optimum: SLSQP from grid point %s (F %.6f) -> %s, F %.6f (%d evaluations)",
                 np.round(points[i], 4).tolist(), F[i], np.round(x, 4).tolist(), refinements[-1]["F"], res.nfev)
    best = max(refinements, key=lambda r: r["F"])
    ends = np.array([(np.array(r["x"]) - box.low) / box.width for r in refinements])
    # the ripple: a fine scan through the best end along every parameter (+-2 % of the width, 41 points)
    scan, x_star, F_star = {}, np.array(best["x"]), best["F"]
    for j, name in enumerate(box.names):
        values = np.clip(x_star[j] + np.linspace(-0.02, 0.02, 41) * box.width[j], box.low[j], box.high[j])
        Fs = []
        for v in values:
            x = x_star.copy()
            x[j] = v
            Fs.append(periodic_F(bench, x))
        k = int(np.argmax(Fs))
        scan[name] = {"values": values.tolist(), "F": Fs, "best_value": float(values[k]), "best_F": float(Fs[k])}
    j_best = max(scan, key=lambda n: scan[n]["best_F"])
    if scan[j_best]["best_F"] > F_star:
        x_star[box.names.index(j_best)] = scan[j_best]["best_value"]
        F_star = scan[j_best]["best_F"]
    doc = {"key": key, "plant": bench.plant, "names": list(box.names), "F_star": float(F_star),
           "x_star": x_star.tolist(), "F_slsqp": best["F"],
           "grid": {"points_per_parameter": grid_points, "simulations": int(points.shape[0]),
                    "spacing": dict(zip(box.names, (box.width / (grid_points - 1)).tolist())),
                    "best_F": float(F[order[0]]), "best_x": points[order[0]].tolist(),
                    "top": [{"x": points[i].tolist(), "F": float(F[i])} for i in order[:10]],
                    "wall_time_s": grid_s},
           "refinements": refinements,
           "refined_spread_unit_cube": float(np.max(np.ptp(ends, axis=0))) if len(ends) > 1 else 0.0,
           "scan": {n: {"best_value": d["best_value"], "best_F": d["best_F"]} for n, d in scan.items()},
           "scan_points": scan,
           "wall_time_s": time.perf_counter() - start}
    write_json_atomic(path, doc, indent=1)
    return doc


# --- results: curves, table, figure -------------------------------------------------------------------------------


def best_curve(events: list[dict], cycles: np.ndarray) -> np.ndarray:
    """Best verified F known after each number of simulated cycles in ``cycles`` (NaN before the first).

    Parameters
    ----------
    events : list of dict
        A trace's events (``cumulative_cycles`` and ``F``, None for a non-verification run).
    cycles : ndarray of int

    Returns
    -------
    ndarray
        Same shape as ``cycles``.
    """
    out = np.full(len(cycles), np.nan)
    best, done = -np.inf, []
    for e in events:
        if e["F"] is not None:
            best = max(best, e["F"])
            done.append((e["cumulative_cycles"], best))
    for c, b in done:
        out[cycles >= c] = b
    return out


def summarise(traces: list[dict], F_star: float | None, budget: int, table_budgets=TABLE_BUDGETS) -> dict:
    """Median and quartiles per method of the best verified F (and the regret, if ``F_star`` is known).

    Parameters
    ----------
    traces : list of dict
        :func:`run_method` results, any methods and seeds.
    F_star : float or None
        The true optimum (None: no regret).
    budget : int
        The curves run from 0 to ``budget`` cycles.
    table_budgets : tuple of int
        The table's budgets (those above ``budget`` are left out).

    Returns
    -------
    dict
        ``cycles``, ``curves`` (per method ``q25``, ``median``, ``q75``), ``table`` (per method and
        budget: seeds, cycles used, median and quartiles of the best F, median regret, F per seed),
        ``winners`` (per budget: the method with the highest median, the runner-up and the margin)
        and ``methods``.
    """
    cycles = np.arange(budget + 1)
    methods = [m for m in METHODS if any(t["method"] == m for t in traces)]
    curves, table = {}, {}
    for m in methods:
        tr = sorted((t for t in traces if t["method"] == m), key=lambda t: t["seed"])
        B = np.vstack([best_curve(t["events"], cycles) for t in tr])
        ok = ~np.isnan(B).any(axis=0)
        q = np.full((3, len(cycles)), np.nan)
        if ok.any():
            q[:, ok] = np.percentile(B[:, ok], [25, 50, 75], axis=0)
        curves[m] = {"q25": q[0], "median": q[1], "q75": q[2]}
        table[m] = {}
        for b in table_budgets:
            if b > budget:
                continue
            vals = B[:, b]
            used = [max([e["cumulative_cycles"] for e in t["events"] if e["cumulative_cycles"] <= b], default=0)
                    for t in tr]
            table[m][str(b)] = {
                "seeds": len(tr), "seeds_with_result": int(np.sum(~np.isnan(vals))),
                "cycles_used_max": int(max(used)),
                "F_median": float(np.median(vals)) if not np.isnan(vals).any() else None,
                "F_q25": float(np.percentile(vals, 25)) if not np.isnan(vals).any() else None,
                "F_q75": float(np.percentile(vals, 75)) if not np.isnan(vals).any() else None,
                "regret_median": (float(F_star - np.median(vals)) if F_star is not None
                                  and not np.isnan(vals).any() else None),
                "F_per_seed": [None if np.isnan(v) else float(v) for v in vals]}
    winners = {}
    for b in table_budgets:
        cands = {m: table[m][str(b)]["F_median"] for m in methods
                 if str(b) in table[m] and table[m][str(b)]["F_median"] is not None}
        if cands:
            ranked = sorted(cands, key=cands.get, reverse=True)
            winners[str(b)] = {"winner": ranked[0], "F_median": cands[ranked[0]],
                               "runner_up": ranked[1] if len(ranked) > 1 else None,
                               "margin": cands[ranked[0]] - cands[ranked[1]] if len(ranked) > 1 else None}
    return {"cycles": cycles, "curves": curves, "table": table, "winners": winners, "methods": methods}


def plot(summary: dict, F_star: float | None, out: str | Path, title: str) -> None:
    """Best verified F and regret against simulated cycles: median line and interquartile band per method.

    Without ``F_star`` (the crawler) only the best verified F is drawn.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2 if F_star is not None else 1, figsize=(11 if F_star is not None else 6, 4.2),
                             constrained_layout=True, squeeze=False)
    ax1, ax2 = axes[0, 0], (axes[0, 1] if F_star is not None else None)
    c = summary["cycles"]
    colours = {"loop": "C3", "random": "C7", "bo": "C0", "tpe": "C2", "cmaes": "C1"}
    for m in summary["methods"]:
        q = summary["curves"][m]
        n = summary["table"][m][next(iter(summary["table"][m]))]["seeds"] if summary["table"][m] else 0
        panels = [(ax1, lambda v: v)] + ([(ax2, lambda v: np.maximum(F_star - v, 1e-6))] if ax2 else [])
        for ax, f in panels:
            ax.plot(c, f(q["median"]), color=colours[m], lw=2 if m == "loop" else 1.4,
                    label=f"{LABELS[m]} ({n} seeds)", drawstyle="steps-post")
            ax.fill_between(c, f(q["q25"]), f(q["q75"]), color=colours[m], alpha=0.18, step="post", lw=0)
    ax1.set_ylabel("best verified F (% body length per cycle)")
    if ax2 is not None:
        ax1.axhline(F_star, color="k", ls=":", lw=1, label=f"F* = {F_star:.4f}")
        ax2.set_yscale("log")
        ax2.set_ylabel("regret F* - F (log scale)")
    for ax in [a for a in (ax1, ax2) if a is not None]:
        ax.set_xlabel("simulated cycles (warm-up, training, test and verification)")
        for b in TABLE_BUDGETS:
            ax.axvline(b, color="0.6", lw=0.6, ls="--")
        ax.grid(alpha=0.3)
    lo = np.nanmin([np.nanmin(summary["curves"][m]["q25"]) for m in summary["methods"]])
    hi = F_star if F_star is not None else np.nanmax([np.nanmax(summary["curves"][m]["q75"])
                                                       for m in summary["methods"]])
    ax1.set_ylim(max(lo, hi - 0.6), hi + 0.03)
    ax1.legend(loc="lower right", fontsize=8)
    fig.suptitle(title, fontsize=10)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)


def render_table(summary: dict) -> str:
    """The Markdown table: per budget and method, median [IQR] best verified F and median regret."""
    lines = ["| budget (cycles) | method | cycles used (max over seeds) | best verified F, median [IQR] | "
             "median regret F* - F |", "|---|---|---|---|---|"]
    for b in TABLE_BUDGETS:
        for m in summary["methods"]:
            r = summary["table"][m].get(str(b))
            if r is None:
                continue
            if r["F_median"] is None:
                lines.append(f"| {b} | {LABELS[m]} | {r['cycles_used_max']} | no verified result in "
                             f"{r['seeds'] - r['seeds_with_result']} of {r['seeds']} seeds | - |")
                continue
            win = " **(best)**" if summary["winners"].get(str(b), {}).get("winner") == m else ""
            regret = "-" if r["regret_median"] is None else f"{r['regret_median']:.5f}"
            lines.append(f"| {b} | {LABELS[m]}{win} | {r['cycles_used_max']} | {r['F_median']:.5f} "
                         f"[{r['F_q25']:.5f}, {r['F_q75']:.5f}] | {regret} |")
    return "\n".join(lines) + "\n"


def _machine() -> dict:
    info = {"python": platform.python_version(), "platform": platform.platform(), "cpus": os.cpu_count()}
    try:
        model = [ln.split(":", 1)[1].strip() for ln in Path("/proc/cpuinfo").read_text().splitlines()
                 if ln.startswith("model name")]
        info["cpu"] = model[0] if model else platform.processor()
    except OSError:
        info["cpu"] = platform.processor()
    info["load_average_start"] = list(os.getloadavg())
    try:
        info["commit"] = subprocess.run(["git", "rev-parse", "HEAD"], cwd=REPO, capture_output=True, text=True,
                                        check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        info["commit"] = None
    return info


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plant", default="swimmer", help="swimmer (default) or crawler (when it exists)")
    parser.add_argument("--methods", nargs="+", default=list(METHODS), choices=METHODS)
    parser.add_argument("--seeds", type=int, default=None, help="seeds per method (default: 10 swimmer, 3 crawler)")
    parser.add_argument("--first-seed", type=int, default=1)
    parser.add_argument("--budget", type=int, default=None, help="cycles per method and seed (550 swimmer, "
                        "300 crawler)")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes")
    parser.add_argument("--out", type=Path, default=Path("results/sample_efficiency"), help="output folder")
    parser.add_argument("--cache", type=Path, default=None, help="simulation cache (default <out>/cache)")
    parser.add_argument("--configfile", nargs="*", default=[], help="config files merged onto config/config.yaml")
    parser.add_argument("--grid-points", type=int, default=None,
                        help="true optimum: grid points per parameter (11 swimmer; 0: no true optimum, crawler)")
    parser.add_argument("--refine", type=int, default=5, help="true optimum: SLSQP starts from the best grid points")
    parser.add_argument("--figure", type=Path, default=None, help="figure (PNG); default <out>/<plant>/figure.png")
    parser.add_argument("--rerun", action="store_true", help="recompute finished traces (through the cache)")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s",
                        stream=sys.stderr)
    wall0 = time.perf_counter()
    cache = args.cache if args.cache is not None else args.out / "cache"
    configfiles = tuple(args.configfile)
    bench = load_bench(args.plant, args.out, cache, configfiles)
    defaults = PLANT_DEFAULTS.get(args.plant, PLANT_DEFAULTS["crawler"])
    seeds = range(args.first_seed, args.first_seed + (args.seeds or defaults["seeds"]))
    budget = args.budget or defaults["budget"]
    methods = [m for m in args.methods if not missing_packages(m)]
    for m in sorted(set(args.methods) - set(methods)):
        log.warning("skipping %s: it needs %s (pip install -e '.[bench]')", m, missing_packages(m))
    machine = _machine()
    t0 = time.perf_counter()
    grid_points = defaults["grid_points"] if args.grid_points is None else args.grid_points
    if grid_points:
        star = true_optimum(bench, configfiles, grid_points, args.refine, args.jobs)
        log.info("F* = %.6f at %s", star["F_star"], np.round(star["x_star"], 4).tolist())
    else:
        star = {"F_star": None, "x_star": None}
        log.info("no true optimum (--grid-points 0): no regret is reported")
    star_wall = time.perf_counter() - t0
    # the slowest methods first, so that the two workers finish together
    order = sorted(methods, key=("bo", "loop", "tpe", "cmaes", "random").index)
    tasks = [(args.plant, args.out, cache, configfiles, m, s, budget, args.rerun) for m in order for s in seeds]
    traces = []
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.jobs, mp_context=get_context("fork")) as pool:
        futures = [pool.submit(_task, t) for t in tasks]
        for fut in as_completed(futures):
            tr = fut.result()
            traces.append(tr)
            best = max(e["F"] for e in tr["events"] if e["F"] is not None)
            print(f"{tr['method']:>6s} seed {tr['seed']:2d}: {tr['simulations']:3d} simulations, "
                  f"{tr['cycles_charged']} cycles, best verified F {best:.4f}, {tr['wall_time_s']:.1f} s, "
                  f"{tr['cache_hits']} cache hits ({len(traces)}/{len(tasks)})", flush=True)
    methods_wall = time.perf_counter() - t0
    summary = summarise(traces, star["F_star"], budget)
    figure = args.figure or bench.out / "figure.png"
    plot(summary, star["F_star"], figure,
         f"{args.plant}: best verified F and regret vs simulated cycles; median and interquartile band, "
         f"{len(seeds)} seeds per method" + (f"; F* = {star['F_star']:.4f}" if star["F_star"] is not None else ""))
    table = render_table(summary)
    write_text_atomic(bench.out / "table.md", table)
    per_method = {m: {"wall_time_s_per_seed_median": float(np.median([t["wall_time_s"] for t in traces
                                                                        if t["method"] == m])),
                      "wall_time_s_total": float(sum(t["wall_time_s"] for t in traces if t["method"] == m)),
                      "cycles_charged": [t["cycles_charged"] for t in traces if t["method"] == m],
                      "cache_hits": int(sum(t["cache_hits"] for t in traces if t["method"] == m)),
                      "simulations": int(sum(t["simulations"] for t in traces if t["method"] == m))}
                  for m in summary["methods"]}
    results = {"format": FORMAT, "plant": args.plant, "budget": budget, "seeds": list(seeds),
               "command": " ".join([Path(sys.executable).name, *sys.argv]), "machine": machine,
               "load_average_end": list(os.getloadavg()), "F_star": star["F_star"], "x_star": star["x_star"],
               "true_optimum_wall_time_s": star_wall, "methods_wall_time_s": methods_wall,
               "total_wall_time_s": time.perf_counter() - wall0, "jobs": args.jobs, "per_method": per_method,
               "table": summary["table"], "winners": summary["winners"],
               "curves": {m: {k: [None if np.isnan(v) else float(v) for v in q[k]] for k in q}
                          for m, q in summary["curves"].items()},
               "figure": str(figure)}
    write_json_atomic(bench.out / "results.json", results, indent=1)
    print(table)
    for b, w in summary["winners"].items():
        margin = f", ahead of {w['runner_up']} by {w['margin']:.4f}" if w["runner_up"] else ""
        print(f"budget {b}: {w['winner']} wins (median best verified F {w['F_median']:.4f}{margin})")
    print(f"F* = {star['F_star']}; wall time {results['total_wall_time_s']:.0f} s "
          f"(true optimum {star_wall:.0f} s, methods {methods_wall:.0f} s) on {args.jobs} workers")
    return 0


if __name__ == "__main__":
    sys.exit(main())
