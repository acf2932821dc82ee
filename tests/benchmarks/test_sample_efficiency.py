"""benchmarks/sample_efficiency.py on a tiny budget: every method's cycles charged equal the cycles simulated.

The cycles simulated are read from the records each method left (their ``cycle_start_s``), and every
record in a method's folder must be one it was charged for. The peers that need the ``bench`` extra
(bayesian-optimization, optuna, cmaes) skip, saying why, when it is not installed; the model-based loop
and random search need nothing extra and always run.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("sample_efficiency", REPO / "benchmarks" / "sample_efficiency.py")
se = importlib.util.module_from_spec(_spec)
sys.modules["sample_efficiency"] = se  # dataclasses look their module up there
_spec.loader.exec_module(se)

# config/test.yaml: 2 training + 1 test simulation of 1 warm-up + 3 cycles, verification 1 + 2 cycles, 2 iterations
LOOP_CYCLES = [3 * (1 + 3) + 2 * (1 + 2), 3 * (1 + 3) + (1 + 2)]  # [18, 15]: the centre is verified at iteration 0
BUDGET = 34  # the loop's two iterations (33 cycles); 11 peer evaluations of 3 cycles (33)


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    root = tmp_path_factory.mktemp("se")
    return se.load_bench("swimmer", root / "out", root / "cache", (str(REPO / "config" / "test.yaml"),))


def _check_accounting(bench, trace):
    folder = bench.out / trace["method"] / f"seed{trace['seed']}"
    simulated = [se.record_cycles(folder / e["record"]) for e in trace["events"]]
    assert [e["cycles"] for e in trace["events"]] == simulated
    assert trace["cycles_charged"] == sum(simulated) <= BUDGET
    assert [e["cumulative_cycles"] for e in trace["events"]] == np.cumsum(simulated).tolist()
    # nothing simulated that was not charged: every record in the method's folder is an event
    on_disk = sorted(str(p.relative_to(folder)) for p in folder.rglob("records/*.h5"))
    assert on_disk == sorted(e["record"] for e in trace["events"])
    verified = [e["F"] for e in trace["events"] if e["F"] is not None]
    assert verified and np.all(np.isfinite(verified))
    return simulated


def test_loop_charges_every_simulated_cycle(bench):
    assert se.loop_cost(bench.run) == LOOP_CYCLES
    trace = se.run_method(bench, "loop", seed=1, budget=BUDGET)
    simulated = _check_accounting(bench, trace)
    assert sum(simulated) == sum(LOOP_CYCLES) == 33
    kinds = [e["kind"] for e in trace["events"]]
    assert kinds == ["train", "train", "test", "verify", "verify", "train", "train", "test", "verify"]
    # its verified F are those of the loop's own verify.json
    folder = bench.out / "loop" / "seed1"
    doc = se.read_json(folder / "iter1" / "verify.json")
    assert trace["events"][-1]["F"] == doc["optimum"]["F_verified"]
    # a budget below one iteration is refused; one below two iterations runs one
    with pytest.raises(se.BudgetExhausted, match="iteration 0 costs 18 cycles"):
        se.run_method(bench, "loop", seed=2, budget=17)
    one = se.run_method(bench, "loop", seed=2, budget=32)
    assert one["cycles_charged"] == 18 and len(one["events"]) == 5


@pytest.mark.parametrize("method", [m for m in se.METHODS if m != "loop"])
def test_peer_charges_every_simulated_cycle(bench, method):
    missing = se.missing_packages(method)
    if missing:
        pytest.skip(f"{method} needs {missing}: pip install -e '.[bench]'")
    trace = se.run_method(bench, method, seed=1, budget=BUDGET)
    simulated = _check_accounting(bench, trace)
    assert simulated == [bench.eval_cycles] * 11 and bench.eval_cycles == 3
    assert all(e["kind"] == "verify" for e in trace["events"])
    box = bench.box
    x = np.array([e["params"] for e in trace["events"]])
    assert np.all((x >= box.low) & (x <= box.high))


def test_rerun_simulates_nothing_new_and_repeats_the_result(bench):
    first = se.run_method(bench, "random", seed=3, budget=10)
    again = se.run_method(bench, "random", seed=3, budget=10, rerun=True)
    assert first["cache_hits"] == 0 and again["cache_hits"] == again["simulations"] == 3
    assert [e["F"] for e in again["events"]] == [e["F"] for e in first["events"]]
    # a finished trace is reused as it is
    assert se.run_method(bench, "random", seed=3, budget=10)["wall_time_s"] == again["wall_time_s"]


def test_the_true_optimum_objective_is_the_verification(bench):
    """periodic_F (in memory, for the grid and SLSQP) equals the evaluator's file-and-cache F."""
    ev = se.PeriodicEvaluator(bench, bench.out / "check", budget=3)
    x = np.array([22.0, 63.0, 5.5, 0.2])
    F = ev(x)
    assert F == pytest.approx(se.periodic_F(bench, x), abs=1e-12)
    assert ev.spent == 3 and ev.affordable == 0
    with pytest.raises(se.BudgetExhausted):
        ev(x)


def test_best_curve_and_summary_numbers():
    events = [{"cumulative_cycles": 12, "F": None}, {"cumulative_cycles": 16, "F": 0.2},
              {"cumulative_cycles": 20, "F": 0.1}, {"cumulative_cycles": 24, "F": 0.3}]
    curve = se.best_curve(events, np.arange(30))
    assert np.isnan(curve[:16]).all() and (curve[16:24] == 0.2).all() and (curve[24:] == 0.3).all()
    traces = [{"method": "random", "seed": s, "events": [{"cumulative_cycles": 4, "F": f}]}
              for s, f in enumerate([0.1, 0.2, 0.4])]
    traces += [{"method": "loop", "seed": 0, "events": [{"cumulative_cycles": 140, "F": 0.45}]}]
    s = se.summarise(traces, F_star=0.5, budget=150, table_budgets=(150,))
    r = s["table"]["random"]["150"]
    assert r["F_median"] == pytest.approx(0.2) and r["regret_median"] == pytest.approx(0.3)
    assert r["F_q25"] == pytest.approx(0.15) and r["F_q75"] == pytest.approx(0.3)
    assert s["winners"]["150"] == {"winner": "loop", "F_median": 0.45, "runner_up": "random",
                                   "margin": pytest.approx(0.25)}


def test_a_missing_plant_is_named(tmp_path):
    with pytest.raises(SystemExit, match="no 'nonesuch' plant in the plant registry .*'swimmer'"):
        se.load_bench("nonesuch", tmp_path, tmp_path / "cache")


@pytest.mark.skipif("crawler" not in se.PLANTS, reason="the crawler plant is not in the plant registry")
def test_crawler_option_resolves(tmp_path):
    """--plant crawler: the default config with the crawler selected; its budget pays for two loop iterations."""
    bench = se.load_bench("crawler", tmp_path, tmp_path / "cache")
    assert bench.plant == "crawler" and (bench.out / "plant_settings.yaml").exists()
    assert np.cumsum(se.loop_cost(bench.run)).tolist() == [140, 276, 412, 548]
    assert se.PLANT_DEFAULTS["crawler"] == {"seeds": 3, "budget": 300, "grid_points": 0}
