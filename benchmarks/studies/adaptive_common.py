"""Shared pieces of the adaptive-model studies (``benchmarks/studies/adaptive_*.py``, ``docs/adaptive.md``).

A *trial* is one swimmer simulation: one warm-up cycle at the box centre and
``cycles`` perturbed cycles drawn uniformly from the box, exactly as the
loop's sampling plan draws them (:func:`analysis.cycle.plan.plan_iteration`, its
seeds ``(seed, iteration, role, index)``), simulated in memory through the
simulation cache API with the default features. Models are the config's
(:func:`analysis.model.chained.chained_model_from_config`) so the benchmarks test
what the loop runs.
"""

from __future__ import annotations

import argparse
import copy
import json
import logging
import platform
from pathlib import Path

import numpy as np

from analysis.cycle.plan import plan_iteration
from analysis.features.extract import Features, extract_features
from analysis.model.chained import chained_model_from_config
from analysis.model.data import PhaseSamples
from analysis.pipeline.config import initial_box, load_config_files, resolve_runs
from fea.cache import simulate_cached

REPO = Path(__file__).resolve().parents[2]
"""The repository root (the config files are read from there)."""

__all__ = ["REPO", "default_run", "trial", "first_cycles", "model_for", "machine", "write_json", "bench_parser",
           "pyplot", "save_figure"]


def default_run() -> dict:
    """The resolved default run on the swimmer (``config/config.yaml`` + ``config/swimmer.yaml``)."""
    config = load_config_files([REPO / "config" / "config.yaml", REPO / "config" / "swimmer.yaml"])
    config["runs"], config["active_runs"] = {"main": {}}, []
    return resolve_runs(config)["main"]


def trial(run: dict, seed: int, cycles: int, drag_ratio: float | None = None, role: str = "train") -> Features:
    """Features of one trial (see the module docstring) from the run's iteration-0 box.

    Parameters
    ----------
    run : dict
        A resolved run config.
    seed : int
        The plan's seed; ``role`` ("train" or "test") selects the plan's generator as in the loop.
    cycles : int
        Perturbed cycles after the warm-up.
    drag_ratio : float, optional
        The swimmer's ``drag_ratio`` setting (default: the run's).
    """
    wf = run["waveform"]
    plans = plan_iteration(initial_box(wf), parameterisation=wf["parameterisation"], seed=seed, iteration=0,
                           n_train=1, n_test=1, cycles=cycles, warmup_cycles=1,
                           initial_temperature_C=wf["initial_temperature_C"])
    plan = plans[0 if role == "train" else 1]
    settings = dict(run["swimmer"])
    if drag_ratio is not None:
        settings["drag_ratio"] = float(drag_ratio)
    record, _ = simulate_cached("swimmer", settings, plan.schedule, None)
    f = run["features"]
    return extract_features(record, sim_id=f"{role}{seed}", warmup_cycles=1, cutoff_harmonics=f["cutoff_harmonics"],
                            filter_order=f["filter_order"], phase=f["phase"], phaser_order=f["phaser_order"])


def first_cycles(samples: PhaseSamples, n: int) -> PhaseSamples:
    """The samples of the first ``n`` cycles (groups) of ``samples``, in stream order."""
    groups = np.unique(samples.group)[:n]
    return samples.subset(np.isin(samples.group, groups))


def model_for(run: dict, estimator: str, cycles: int, **overrides):
    """An unfitted chained model of the run's ``model`` section with ``estimator`` and ``overrides``.

    The batch model's cross-validation folds are capped at the number of training ``cycles``.
    """
    model = copy.deepcopy(run["model"])
    model.update(estimator=estimator, **overrides)
    model["cv_folds"] = min(model["cv_folds"], cycles)
    return chained_model_from_config(model)


def machine() -> dict:
    """Where the numbers were measured."""
    return {"python": platform.python_version(), "numpy": np.__version__, "machine": platform.machine(),
            "processor": platform.processor() or platform.machine()}


def write_json(path: Path, doc: dict) -> None:
    """Write ``doc`` atomically (the project's atomic writer)."""
    from fea.core.atomic import write_json_atomic

    path.parent.mkdir(parents=True, exist_ok=True)
    write_json_atomic(path, json.loads(json.dumps(doc, allow_nan=True)), indent=1)


def bench_parser(doc: str, out: str, figure: str, prog: str | None = None) -> argparse.ArgumentParser:
    """The benchmarks' command line: ``--out`` (JSON, default ``out``) and ``--figure`` (PNG, default ``figure``).

    ``prog`` names the command in the usage line (e.g. ``python -m benchmarks.studies.adaptive_environment``).
    Also sends INFO log lines to the console.
    """
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    parser = argparse.ArgumentParser(prog=prog, description=doc.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path(out), help="the numbers, JSON")
    parser.add_argument("--figure", type=Path, default=Path(figure), help="the figure, PNG")
    return parser


def pyplot():
    """``matplotlib.pyplot`` on the non-interactive Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: Path) -> None:
    """Lay out and write ``fig`` to ``path`` (its folder made if needed), atomically."""
    from fea.core.atomic import atomic_path

    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
