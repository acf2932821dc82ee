"""Verify the chained model against the swimmer's ground truth (issue: data-driven model).

Run:  python -m benchmarks.studies.verify_swimmer_model [--seeds 20261214 1 2] [--json docs/model_verification.json]
                                                         [--figure docs/figures/swimmer_connection.png]

For each seed: the default iteration-0 budget (10 x 10 training cycles plus 2
held-out test simulations, full box, default swimmer), the default model, and
these numbers: the phase-averaged relative Frobenius error of the fitted
connection against A(theta_r(phi)), the one-step Gammas on the test
simulations, the nominal periodic cycle's predicted and simulated
displacement, and the free-running error on the held-out cycles.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from analysis.cycle.box import Box  # noqa: E402
from analysis.model.chained import ChainedModel  # noqa: E402
from analysis.features.extract import extract_features  # noqa: E402
from analysis.model.metrics import evaluate_model  # noqa: E402
from analysis.cycle.plan import plan_iteration  # noqa: E402
from analysis.model.data import PhaseSamples  # noqa: E402
from analysis.cycle.waveforms import DEFAULT_FULL_RANGES, build_schedule  # noqa: E402
from fea.core.atomic import atomic_path, write_json_atomic  # noqa: E402
from fea.plants.swimmer import SwimmerSettings, local_connection, simulate_swimmer  # noqa: E402


def verify(seed: int, settings: SwimmerSettings, model_params: dict | None = None,
           cutoff_harmonics: float = 48.0) -> tuple[dict, ChainedModel]:
    box = Box.from_mapping(DEFAULT_FULL_RANGES, "symmetric")
    plans = plan_iteration(box, parameterisation="symmetric", seed=seed, iteration=0, n_train=10, n_test=2,
                           cycles=10, warmup_cycles=1, initial_temperature_C=50.0)
    feats = [extract_features(simulate_swimmer(p.schedule, settings), sim_id=p.sim_id, warmup_cycles=1,
                              cutoff_harmonics=cutoff_harmonics) for p in plans]
    train = [f for f in feats if f.sim_id.startswith("train")]
    test = [f for f in feats if f.sim_id.startswith("test")]
    model = ChainedModel(**(model_params or {})).fit(PhaseSamples.from_features(train))
    phase = np.linspace(0, 2 * np.pi, 240, endpoint=False)
    A = model.locomotion_.connection(phase)
    truth = local_connection(model.limit_cycle_.predict(phase)[0])
    rel = np.linalg.norm(A - truth, axis=(1, 2)) / np.linalg.norm(truth, axis=(1, 2))
    nominal = np.tile(box.centre, (4, 1))
    sim = extract_features(simulate_swimmer(build_schedule(nominal, "symmetric", 50.0), settings), warmup_cycles=1)
    true_dx = float(sim.dx_percent[1:].mean())
    pred_dx = float(model.simulate(nominal, "symmetric", 50.0).dx_percent[0])
    metrics = evaluate_model(model, test)
    return {
        "seed": seed,
        "connection_rel_error_mean": float(rel.mean()),
        "connection_rel_error_max": float(rel.max()),
        "gamma_r_dot": metrics["gamma_r_dot"],
        "gamma_xi": metrics["gamma_xi"],
        "gamma_xi_measured_r_dot": metrics["gamma_xi_measured_r_dot"],
        "nominal_dx_true_percent": true_dx,
        "nominal_dx_pred_percent": pred_dx,
        "nominal_dx_rel_error": abs(pred_dx / true_dx - 1),
        "free_run_rel_error": metrics["free_run"]["rel_error"],
        "alpha_actuator": model.actuator_.alpha_,
        "alpha_locomotion": model.locomotion_.alpha_,
    }, model


def plot_connection(model: ChainedModel, path: Path) -> None:
    phase = np.linspace(0, 2 * np.pi, 240, endpoint=False)
    A = model.locomotion_.connection(phase)
    truth = local_connection(model.limit_cycle_.predict(phase)[0])
    fig, axes = plt.subplots(3, 2, figsize=(8, 7), sharex=True)
    rows, cols = ("x", "y", "theta"), ("alpha1", "alpha2")
    for i in range(3):
        for j in range(2):
            ax = axes[i, j]
            ax.plot(phase, truth[:, i, j], "k--", lw=2, label="true A(theta_r(phi))")
            ax.plot(phase, A[:, i, j], "C1", lw=1.5, label="fitted (kinematic form)")
            ax.set_title(f"A[{rows[i]}, {cols[j]}]", fontsize=9)
            ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("phase (rad)")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Swimmer: fitted local connection against the truth on the limit cycle")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format=path.suffix.lstrip(".") or "png")
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.studies.verify_swimmer_model",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[20261214, 1, 2])
    parser.add_argument("--json", type=Path)
    parser.add_argument("--figure", type=Path, default=Path("docs/figures/swimmer_connection.png"))
    args = parser.parse_args()
    settings = SwimmerSettings()
    results = []
    for k, seed in enumerate(args.seeds):
        res, model = verify(seed, settings)
        results.append(res)
        if k == 0:
            plot_connection(model, args.figure)
        print(f"seed {seed:>9}: A error {100 * res['connection_rel_error_mean']:.1f} % (max "
              f"{100 * res['connection_rel_error_max']:.1f} %), Gamma r_dot {res['gamma_r_dot']:.3f}, "
              f"Gamma xi {res['gamma_xi']:.3f}, nominal dx {res['nominal_dx_pred_percent']:.4f} vs "
              f"{res['nominal_dx_true_percent']:.4f} %BL ({100 * res['nominal_dx_rel_error']:.1f} %), "
              f"free-run {100 * res['free_run_rel_error']:.1f} %")
    if args.json:
        write_json_atomic(args.json, results, sort_keys=False)


if __name__ == "__main__":
    main()
