"""The sample-efficiency study on a tiny budget: every method's cycles charged equal the cycles simulated.

The cycles simulated are read from the records each method left (their ``cycle_start_s``), and every
record in a method's folder must be one it was charged for. The loop runs through the workflow
(Snakemake) as a user runs it. The peers that need the ``bench`` extra (bayesian-optimization, optuna,
cmaes) skip, saying why, when it is not installed; the loop and random search always run.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from analysis.study.bench import BudgetExhausted, load_bench, loop_settings
from analysis.study.evaluator import PeriodicEvaluator, periodic_F, record_cycles
from analysis.pipeline.layout import checked_sims, simulation_cycles
from analysis.study.loop import loop_cost
from analysis.study.peers import missing_packages
from analysis.study.traces import METHODS, best_curve, run_method, summarise
from fea.core.atomic import read_json, write_json_atomic
from fea.plants.registry import PLANTS

REPO = Path(__file__).resolve().parents[3]

# config/test.yaml: 2 training + 1 test simulation of 1 warm-up + 3 cycles, verification 1 + 2 cycles, 2 iterations
LOOP_CYCLES = [3 * (1 + 3) + 2 * (1 + 2), 3 * (1 + 3) + (1 + 2)]  # [18, 15]: the centre is verified at iteration 0
BUDGET = 34  # the loop's two iterations (33 cycles); 11 peer evaluations of 3 cycles (33)


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    root = tmp_path_factory.mktemp("se")
    return load_bench("swimmer", root / "out", root / "cache", (str(REPO / "config" / "test.yaml"),))


def _check_accounting(bench, trace):
    folder = bench.out / trace["method"] / f"seed{trace['seed']}"
    simulated = [record_cycles(folder / e["record"]) for e in trace["events"]]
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
    assert loop_cost(bench.run) == LOOP_CYCLES
    trace = run_method(bench, "loop", seed=1, budget=BUDGET)
    simulated = _check_accounting(bench, trace)
    assert sum(simulated) == sum(LOOP_CYCLES) == 33
    kinds = [e["kind"] for e in trace["events"]]
    assert kinds == ["train", "train", "test", "verify", "verify", "train", "train", "test", "verify"]
    # its verified F are those of the loop's own verify.json
    folder = bench.out / "loop" / "seed1"
    doc = read_json(folder / "results" / "main" / "iter1" / "verify.json")
    assert trace["events"][-1]["F"] == doc["optimum"]["F_verified"]
    # a budget below one iteration is refused; one below two iterations runs one
    with pytest.raises(BudgetExhausted, match="iteration 0 costs 18 cycles"):
        run_method(bench, "loop", seed=2, budget=17)
    one = run_method(bench, "loop", seed=2, budget=32)
    assert one["cycles_charged"] == 18 and len(one["events"]) == 5


@pytest.mark.parametrize("method", [m for m in METHODS if m != "loop"])
def test_peer_charges_every_simulated_cycle(bench, method):
    missing = missing_packages(method)
    if missing:
        pytest.skip(f"{method} needs {missing}: pip install -e '.[bench]'")
    trace = run_method(bench, method, seed=1, budget=BUDGET)
    simulated = _check_accounting(bench, trace)
    assert simulated == [bench.eval_cycles] * 11 and bench.eval_cycles == 3
    assert all(e["kind"] == "verify" for e in trace["events"])
    box = bench.box
    x = np.array([e["params"] for e in trace["events"]])
    assert np.all((x >= box.low) & (x <= box.high))


def test_rerun_simulates_nothing_new_and_repeats_the_result(bench):
    first = run_method(bench, "random", seed=3, budget=10)
    again = run_method(bench, "random", seed=3, budget=10, rerun=True)
    assert first["cache_hits"] == 0 and again["cache_hits"] == again["simulations"] == 3
    assert [e["F"] for e in again["events"]] == [e["F"] for e in first["events"]]
    # a finished trace is reused as it is
    assert run_method(bench, "random", seed=3, budget=10)["wall_time_s"] == again["wall_time_s"]


def test_the_true_optimum_objective_is_the_verification(bench):
    """periodic_F (in memory, for the grid and SLSQP) equals the evaluator's file-and-cache F."""
    ev = PeriodicEvaluator(bench, bench.out / "check", budget=3)
    x = np.array([22.0, 63.0, 5.5, 0.2])
    F = ev(x)
    assert F == pytest.approx(periodic_F(bench, x), abs=1e-12)
    assert ev.spent == 3 and ev.affordable == 0
    with pytest.raises(BudgetExhausted):
        ev(x)


def test_best_curve_and_summary_numbers():
    events = [{"cumulative_cycles": 12, "F": None}, {"cumulative_cycles": 16, "F": 0.2},
              {"cumulative_cycles": 20, "F": 0.1}, {"cumulative_cycles": 24, "F": 0.3}]
    curve = best_curve(events, np.arange(30))
    assert np.isnan(curve[:16]).all() and (curve[16:24] == 0.2).all() and (curve[24:] == 0.3).all()
    traces = [{"method": "random", "seed": s, "events": [{"cumulative_cycles": 4, "F": f}]}
              for s, f in enumerate([0.1, 0.2, 0.4])]
    traces += [{"method": "loop", "seed": 0, "events": [{"cumulative_cycles": 140, "F": 0.45}]}]
    s = summarise(traces, F_star=0.5, budget=150, table_budgets=(150,))
    r = s["table"]["random"]["150"]
    assert r["F_median"] == pytest.approx(0.2) and r["regret_median"] == pytest.approx(0.3)
    assert r["F_q25"] == pytest.approx(0.15) and r["F_q75"] == pytest.approx(0.3)
    assert s["winners"]["150"] == {"winner": "loop", "F_median": 0.45, "runner_up": "random",
                                   "margin": pytest.approx(0.25)}


def test_a_missing_plant_is_named(tmp_path):
    with pytest.raises(SystemExit, match="no 'nonesuch' plant in the plant registry .*'swimmer'"):
        load_bench("nonesuch", tmp_path, tmp_path / "cache")


@pytest.mark.skipif("crawler" not in PLANTS, reason="the crawler plant is not in the plant registry")
def test_crawler_option_resolves(tmp_path):
    """--plant crawler: the default config with the crawler selected; its budget pays for two loop iterations."""
    bench = load_bench("crawler", tmp_path, tmp_path / "cache")
    assert bench.plant == "crawler" and (bench.out / "plant_settings.yaml").exists()
    assert np.cumsum(loop_cost(bench.run)).tolist() == [140, 276, 412, 548]


def test_loop_settings_leave_out_the_keys_that_do_not_act(swimmer_run):
    """The sample-efficiency benchmark's key: adaptive-only and gate keys do not change a batch loop's settings."""
    batch = loop_settings(swimmer_run())
    assert batch == loop_settings(swimmer_run({"model": {"lambda_rls": 0.7, "rls_samples_per_cycle": 960},
                                               "sampling": {"gate_min_cycles": 7}}))
    assert "lambda_rls" not in batch["model"] and "stop_at_gamma" not in batch["sampling"]
    assert batch != loop_settings(swimmer_run({"model": {"window_width": 3.0}}))
    rls = loop_settings(swimmer_run({"model": {"estimator": "rls"}}))
    assert rls["model"]["estimator"] == "rls" and rls["model"]["rls_samples_per_cycle"] == 480
    assert rls != loop_settings(swimmer_run({"model": {"estimator": "rls", "rls_samples_per_cycle": 960}}))
    gated = loop_settings(swimmer_run({"model": {"estimator": "rls"}, "sampling": {"stop_at_gamma": 0.5}}))
    assert gated["sampling"]["stop_at_gamma"] == 0.5 and gated["sampling"]["gate_min_cycles"] == 5


def test_a_killed_peer_resumes_from_its_last_evaluation(bench):
    """A task killed after its first evaluation replays it from the journal and simulates only the rest."""
    full = run_method(bench, "random", seed=5, budget=10)
    folder = bench.out / "random" / "seed5"
    journal = read_json(folder / "journal.json")
    assert len(journal["events"]) == 3 and full["replayed"] == 0
    (folder / "trace.json").unlink()  # killed before the trace was written, after evaluation 1
    write_json_atomic(folder / "journal.json", dict(journal, events=journal["events"][:1]))
    resumed = run_method(bench, "random", seed=5, budget=10)
    assert resumed["replayed"] == 1 and resumed["events"] == full["events"]
    # a journal whose point the optimiser does not ask for is dropped from there: simulated (cache hits) again
    (folder / "trace.json").unlink()
    changed = [dict(e, params=[p + 0.5 for p in e["params"]]) for e in journal["events"]]
    write_json_atomic(folder / "journal.json", dict(journal, events=changed))
    again = run_method(bench, "random", seed=5, budget=10)
    assert again["replayed"] == 0 and [e["F"] for e in again["events"]] == [e["F"] for e in full["events"]]
    # another budget is another task: the folder starts again
    other = run_method(bench, "random", seed=5, budget=7)
    assert other["replayed"] == 0 and len(other["events"]) == 2


def test_a_killed_loop_resumes_through_snakemake(bench):
    """The loop's unfinished task keeps its folder; Snakemake reruns nothing that finished."""
    full = run_method(bench, "loop", seed=2, budget=32)  # one iteration (the charging test runs it too)
    folder = bench.out / "loop" / "seed2"
    (folder / "trace.json").unlink()
    resumed = run_method(bench, "loop", seed=2, budget=32)
    assert resumed["events"] == full["events"]
    assert "Nothing to be done" in (folder / "snakemake.log").read_text()


def test_the_loop_is_charged_for_its_acquisitions(bench):
    """Each acquisition is one more periodic verification run: warm-up + verify_cycles, every iteration."""
    run = {**bench.run, "optimisation": {**bench.run["optimisation"], "acquisitions": 2}}
    assert loop_cost(run) == [c + 2 * (1 + 2) for c in LOOP_CYCLES]
    assert checked_sims(run, 0) == ["optimum", "centre", "acq00", "acq01"] and checked_sims(run, 1)[0] == "optimum"
    assert simulation_cycles(run, "acq01") == simulation_cycles(run, "optimum") == 3


def test_a_peer_trace_outlives_a_change_of_the_loop_settings(bench, tmp_path):
    """The peers do not run the loop: another loop setting on the same measurement reuses their traces."""
    first = run_method(bench, "random", seed=7, budget=6)
    variant = tmp_path / "variant.yaml"
    variant.write_text("optimisation:\n  shrink_factor: 0.5\n  acquisitions: 3\n")
    other = load_bench("swimmer", bench.out.parent, bench.cache, (str(REPO / "config" / "test.yaml"), str(variant)))
    assert other.key() != bench.key() and other.measure_key() == bench.measure_key()
    assert run_method(other, "random", seed=7, budget=6)["wall_time_s"] == first["wall_time_s"]  # reused as it is
