"""How well a Gaussian process of the verified F predicts held-out verified cycles, per kernel and data size.

Reads every verified cycle of the study files under the given folders (``trace.json``, ``journal.json``,
``*interim*.json``; :func:`analysis.study.reference.best_verified`'s reader), draws random training
subsets of ``n`` cycles, fits :class:`analysis.optimise.acquisition.ResidualGP` (zero prior) with one
shared length scale and with one per parameter, and scores its prediction of the other cycles:
negative log predictive density (lower is better), the fraction within 2 standard deviations (0.95
for a calibrated process), Spearman's rank correlation and the RMS error. No simulation is run.

Run from the repository root::

    python -m benchmarks.tools.gp_calibration docs/data/sample_efficiency/crawler --plant crawler --sizes 8 12 20 40 80
"""

from __future__ import annotations

import argparse
import json
import warnings
from pathlib import Path

import numpy as np
from scipy.stats import norm, spearmanr

from analysis.optimise.acquisition import ResidualGP
from analysis.pipeline.config import full_box, load_config_files, resolve_runs
from analysis.pipeline.workdir import REPO


def verified_cycles(folders: list[Path], names: int) -> tuple[np.ndarray, np.ndarray]:
    """Every distinct verified cycle (params (n, p), F (n,)) of the study files under ``folders``."""
    seen = {}
    for folder in folders:
        for path in sorted(set(folder.rglob("*trace.json")) | set(folder.rglob("*journal.json"))
                           | set(folder.rglob("*interim*.json"))):
            for e in json.loads(path.read_text()).get("events", []):
                if e.get("F") is not None and e.get("params") is not None and len(e["params"]) == names:
                    seen[tuple(np.round(e["params"], 10))] = float(e["F"])
    return np.array(list(seen), dtype=float), np.array(list(seen.values()), dtype=float)


def score(z: np.ndarray, F: np.ndarray, sizes: list[int], repeats: int, seed: int) -> dict:
    """Median scores over ``repeats`` random subsets per size, for both kernels."""
    rng = np.random.default_rng(seed)
    out = {}
    for n in sizes:
        rows = {"shared": [], "per parameter": []}
        for _ in range(repeats):
            idx = rng.permutation(len(F))
            train, test = idx[:n], idx[n:]
            for kernel, below in (("shared", 10 ** 6), ("per parameter", 0)):
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    gp = ResidualGP(isotropic_below=below).fit(z[train], F[train])
                mean, sd = gp.predict(z[test])
                sd = np.maximum(sd, 1e-9)
                rows[kernel].append((float(-np.mean(norm.logpdf(F[test], mean, sd))),
                                     float(np.mean(np.abs(F[test] - mean) < 2 * sd)),
                                     float(spearmanr(mean, F[test]).statistic),
                                     float(np.sqrt(np.mean((mean - F[test]) ** 2)))))
        out[n] = {k: np.median(np.array(v), axis=0).tolist() for k, v in rows.items()}
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+", type=Path, help="study folders (searched recursively)")
    parser.add_argument("--plant", default="crawler", help="the plant whose default box normalises the cycles")
    parser.add_argument("--sizes", nargs="+", type=int, default=[8, 12, 20, 40, 80])
    parser.add_argument("--repeats", type=int, default=8, help="random subsets per size")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    overlay = [] if args.plant == "crawler" else [REPO / "config" / f"{args.plant}.yaml"]
    run = resolve_runs(load_config_files([REPO / "config" / "config.yaml", *overlay]))["main"]
    box = full_box(run["waveform"])
    params, F = verified_cycles(args.folders, len(box.names))
    if len(F) < max(args.sizes) + 10:
        raise SystemExit(f"{len(F)} verified cycles found; --sizes up to {max(args.sizes)} needs at least "
                         f"{max(args.sizes) + 10} (10 held out)")
    z = np.clip((params - box.low) / box.width, 0.0, 1.0)
    result = score(z, F, args.sizes, args.repeats, args.seed)
    print(f"{len(F)} verified cycles; median over {args.repeats} random training subsets per size\n")
    print("| points | length scales | NLPD | within 2 sd | rank correlation | RMS error |")
    print("|---|---|---|---|---|---|")
    for n, rows in result.items():
        for kernel, (nlpd, cover, rho, rms) in rows.items():
            print(f"| {n} | {kernel} | {nlpd:.2f} | {cover:.2f} | {rho:.3f} | {rms:.3f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
