"""A three-iteration run summary of the default swimmer's shape, for rendering and plotting tests."""

from analysis.report.results import to_mapping
from analysis.report.summary import RunSummary, final_optimum

PARAMS = ("T_low", "T_high", "t_cycle", "eta_ramp")
FULL_RANGES = {"T_low": [20.0, 41.0], "T_high": [45.0, 65.0], "t_cycle": [2.0, 8.0], "eta_ramp": [0.03125, 1.0]}


def _iteration(k: int, f_verified: float) -> dict:
    """One iteration: a box shrunk towards the cold, hot, steep corner, with its optimum on the full range's edge."""
    box = {n: [lo, lo + (hi - lo) * 0.65 ** k] for n, (lo, hi) in FULL_RANGES.items()}
    box["T_high"] = [65.0 - 20.0 * 0.65 ** k, 65.0]
    optimum = {"params": {"T_low": 20.0, "T_high": 65.0, "t_cycle": 5.96, "eta_ramp": 0.03125},
               "dx_pred_percent": 0.7681, "dx_verified_percent": 0.7646, "dx_rel_error": 0.0046,
               "F_pred": f_verified + 0.003, "F_verified": f_verified, "t_cycle_h": 5.96}
    results = {
        "box": box,
        "model": {"gamma_r_dot": 0.91, "gamma_xi": 0.87, "free_run_dx_rel_error": 0.05, "train_simulations": 10},
        "sampled": {"simulations": 12, "cycles_simulated": 120, "cycles_measured": 108,
                    "dx_percent_per_cycle": {"mean": 0.2 + 0.1 * k, "min": -0.1, "max": 0.5 + 0.1 * k},
                    "best_F": 0.3277, "best_params": optimum["params"]},
        "optimum": optimum,
        "acquisitions": [],
    }
    if k == 0:
        results["centre"] = {"F_pred": -0.09, "F_verified": -0.0923, "dx_verified_percent": 0.1579}
    return {"results": results, "execution": {"simulations": 14, "cycles": 132 + (8 if k == 0 else 4),
                                              "cache": {"hits": 3, "misses": 11}, "wall_time_s": 12.5}}


def example_summary() -> dict:
    """A run summary as ``summary.json`` holds it: final verified F 0.4667, margins +0.1390 and +0.5590."""
    doc = {"format": RunSummary.FORMAT, "run": "main", "plant": "swimmer", "seed": 20261214,
           "parameterisation": "symmetric", "lambda_percent_per_h": 0.05,
           "iterations": {str(k): _iteration(k, f) for k, f in enumerate((0.41, 0.45, 0.4667))}}
    return {**doc, "final": to_mapping(typed(doc).final)}


def typed(doc: dict) -> RunSummary:
    """The :class:`RunSummary` of a (possibly edited) summary mapping; its ``final`` follows the iterations."""
    return RunSummary.from_json({k: v for k, v in doc.items() if k != "final"}, "example summary")


def final_of(doc: dict) -> dict:
    """The ``final`` mapping the iterations of ``doc`` give."""
    return to_mapping(final_optimum(typed(doc).iterations))
