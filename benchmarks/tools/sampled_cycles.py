"""How well a loop's sampled (perturbed, non-periodic) cycles measure the periodic F at their parameters.

Each cycle of a training or test simulation has its own parameters and a measured displacement, so it is a
measurement of ``F`` there, but not of the periodic ``F``: it starts from the state the cycle before it left.
``export`` writes a loop task's sampled cycles (every iteration's training and test simulations, after the
warm-up) to a small JSON file; ``compare`` fits a Gaussian process (Matern 5/2, one length scale per
parameter) to every distinct verified cycle of the study files under the given folders, predicts the periodic
``F`` at each sampled cycle, and prints the correlation, the rank correlation, the mean offset and the RMS
difference, beside the process's own 5-fold cross-validated RMS error on the verified cycles (how far the
reference itself can be trusted). No simulation is run::

    python -m benchmarks.tools.sampled_cycles export results/se/crawler_small_trust/crawler/loop/seed1 \\
        --out docs/data/sample_efficiency/crawler/crawler_small_trust/loop_seed1_sampled.json
    python -m benchmarks.tools.sampled_cycles compare docs/data/sample_efficiency/crawler \\
        --sampled docs/data/sample_efficiency/crawler/crawler_small_trust/loop_seed1_sampled.json
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

import numpy as np
from scipy.stats import spearmanr

from analysis.optimise.objective import Objective
from analysis.pipeline.config import full_box, load_config_files, resolve_runs
from analysis.pipeline.steps.acquire import sampled_points
from analysis.pipeline.workdir import REPO
from benchmarks.tools.gp_calibration import verified_cycles
from fea.core.atomic import write_json_atomic

FORMAT = "gelcrawl-sampled-cycles/1"


def export(task: Path, out: Path) -> dict:
    """The sampled cycles of a loop task folder (``<task>/results/main/iter*/features/{train,test}*.h5``) as a
    mapping with their parameter names, parameters (m, p) and ``F`` (m,), scored with the task's lambda (its
    ``config/config.yaml`` and ``study.yaml``); written to ``out``."""
    configs = [task / "config" / "config.yaml", task / "study.yaml"]
    missing = [str(c) for c in configs if not c.is_file()]
    if missing:
        raise FileNotFoundError(f"{task} is not a loop task folder: no {', '.join(missing)}")
    run = resolve_runs(load_config_files(configs))["main"]
    features = sorted(str(p) for p in (task / "results" / "main").glob("iter*/features/t*.h5"))
    if not features:
        raise FileNotFoundError(f"no sampled features (results/main/iter*/features/train*.h5, test*.h5) under {task}")
    params, F = sampled_points(features, Objective.from_config(run))
    doc = {"format": FORMAT, "names": list(full_box(run["waveform"]).names), "params": params.tolist(),
           "F": F.tolist(), "source": str(task)}
    write_json_atomic(out, doc)
    return doc


def compare(folders: list[Path], sampled: Path, plant: str = "crawler", seed: int = 0,
            max_verified: int = 500) -> dict:
    """Agreement of the sampled cycles' ``F`` with a process of every verified cycle under ``folders``, in the
    default box of ``plant`` (the main config, with ``config/<plant>.yaml`` for another plant); at most
    ``max_verified`` of them, drawn at random (a process's cost grows with the cube of its points)."""
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel

    doc = json.loads(sampled.read_text())
    if doc.get("format") != FORMAT:
        raise ValueError(f"{sampled}: expected a {FORMAT} file, got format {doc.get('format')!r}")
    overlay = [] if plant == "crawler" else [REPO / "config" / f"{plant}.yaml"]
    run = resolve_runs(load_config_files([REPO / "config" / "config.yaml", *overlay]))["main"]
    box = full_box(run["waveform"])
    if list(box.names) != doc["names"]:
        raise ValueError(f"{sampled}: parameters {doc['names']}, the box's are {list(box.names)}")
    params, F = verified_cycles(folders, len(box.names))
    if len(F) < 20:
        raise ValueError(f"{len(F)} verified cycles under {[str(f) for f in folders]}; at least 20 are needed")
    if len(F) > max_verified:
        keep = np.sort(np.random.default_rng(seed).choice(len(F), max_verified, replace=False))
        params, F = params[keep], F[keep]
    z = (params - box.low) / box.width
    zs = (np.asarray(doc["params"], dtype=float) - box.low) / box.width
    Fs = np.asarray(doc["F"], dtype=float)

    def process(zz, yy):
        kernel = (ConstantKernel(1.0) * Matern(np.full(z.shape[1], 0.3), (0.01, 100.0), nu=2.5)
                  + WhiteKernel(1e-3, (1e-8, 1.0)))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return GaussianProcessRegressor(kernel, normalize_y=True, n_restarts_optimizer=2,
                                            random_state=seed).fit(zz, yy)

    periodic = process(z, F).predict(zs)
    folds = np.random.default_rng(seed).permutation(len(F)) % 5
    cv = np.empty_like(F)
    for k in range(5):
        cv[folds == k] = process(z[folds != k], F[folds != k]).predict(z[folds == k])
    return {"verified": int(len(F)), "sampled": int(len(Fs)),
            "correlation": float(np.corrcoef(Fs, periodic)[0, 1]),
            "rank_correlation": float(spearmanr(Fs, periodic).statistic),
            "mean_offset": float(np.mean(Fs - periodic)),
            "rms_difference": float(np.sqrt(np.mean((Fs - periodic) ** 2))),
            "reference_cv_rms": float(np.sqrt(np.mean((cv - F) ** 2))),
            "F_spread": float(np.std(Fs))}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    ex = sub.add_parser("export", help="a loop task's sampled cycles to JSON")
    ex.add_argument("task", type=Path, help="the loop task folder (<study>/<plant>/loop/seed<k>)")
    ex.add_argument("--out", type=Path, required=True)
    co = sub.add_parser("compare", help="the sampled cycles against a process of the verified cycles")
    co.add_argument("folders", nargs="+", type=Path, help="study folders with verified cycles (searched recursively)")
    co.add_argument("--sampled", type=Path, required=True, help="a file written by export")
    co.add_argument("--plant", default="crawler", help="the plant whose default box normalises the cycles")
    co.add_argument("--max-verified", type=int, default=500, help="verified cycles used at most (default 500)")
    args = parser.parse_args(argv)
    if args.command == "export":
        doc = export(args.task, args.out)
        print(f"{len(doc['F'])} sampled cycles -> {args.out}")
        return 0
    if args.max_verified < 20:
        parser.error(f"--max-verified {args.max_verified}: expected at least 20 verified cycles")
    r = compare(args.folders, args.sampled, args.plant, max_verified=args.max_verified)
    print(f"{r['sampled']} sampled cycles against a process of {r['verified']} verified cycles:\n"
          f"  correlation {r['correlation']:.3f}, rank correlation {r['rank_correlation']:.3f}\n"
          f"  mean offset (sampled - periodic) {r['mean_offset']:+.3f}, RMS difference {r['rms_difference']:.3f}"
          f" (spread of the sampled F {r['F_spread']:.3f})\n"
          f"  the process's own 5-fold cross-validated RMS error on the verified cycles {r['reference_cv_rms']:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
