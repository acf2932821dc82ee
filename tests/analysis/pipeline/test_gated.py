"""The Gamma-gated loop: it stops early, deterministically, and a rerun after a kill gives the same stopping point."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from analysis.model.chained import chained_model_from_config, rebase_chained
from analysis.pipeline.config import load_config_files, resolve_runs
from analysis.pipeline.gated import loop_settings, run_gated_loop

REPO = Path(__file__).resolve().parents[3]
SWIMMER = REPO / "config" / "swimmer.yaml"  # the default config is the crawler's: the gated loop runs on the swimmer

TINY = {
    "sampling": {"train_simulations": 4, "test_simulations": 1, "cycles_per_simulation": 3, "warmup_cycles": 1,
                 "stop_at_gamma": 0.5, "gate_min_cycles": 3},
    "model": {"estimator": "rls", "n_windows": 8, "coefficient_order": 3},
    "optimisation": {"iterations": 2, "random_starts": 1, "verify_cycles": 2},
}


def _config(tmp_path: Path, name: str, **sampling) -> Path:
    doc = json.loads(json.dumps(TINY))
    doc["sampling"].update(sampling)
    doc["cache_dir"] = str(tmp_path / f"cache_{name}")
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def _run(config: Path) -> dict:
    return resolve_runs(load_config_files([REPO / "config" / "config.yaml", SWIMMER, config]))["main"]


def _results(folder: Path) -> dict:
    out = {}
    for it in sorted(folder.glob("iter*")):
        for name in ("gate.json", "verify.json", "samples.json", "box.json"):
            out[f"{it.name}/{name}"] = json.loads((it / name).read_text())
        opt = json.loads((it / "optimum.json").read_text())
        opt.pop("wall_time_s")
        out[f"{it.name}/optimum.json"] = opt
        out[f"{it.name}/records"] = sorted(p.name for p in (it / "records").glob("*.h5"))
    out["events"] = json.loads((folder / "events.json").read_text())
    return out


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("gated_ref")
    config = _config(tmp, "ref")
    run_gated_loop(_run(config), tmp / "out")
    return tmp, _results(tmp / "out")


def test_the_gate_stops_each_iteration_early_and_is_charged_for_what_it_simulates(reference):
    _, res = reference
    for k in (0, 1):
        gate = res[f"iter{k}/gate.json"]
        assert gate["stopped_early"] and len(gate["simulated"]) < len(gate["planned"]) == 4
        assert min(gate["gamma_actuator"][-1], gate["gamma_locomotion"][-1]) >= 0.5
        assert gate["cycles"] >= 3
        # every simulation before the last one had 3 cycles or more and did not pass the gate
        for j in range(len(gate["simulated"]) - 1):
            assert min(gate["gamma_actuator"][j], gate["gamma_locomotion"][j]) < 0.5
        simulated = set(gate["simulated"]) | {"test00", "optimum"} | ({"centre"} if k == 0 else set())
        assert set(p[:-3] for p in res[f"iter{k}/records"]) == simulated
    events = res["events"]["events"]
    assert res["events"]["cycles"] == sum(e["cycles"] for e in events) == events[-1]["cumulative_cycles"]


def test_a_gate_that_never_opens_simulates_the_whole_plan(tmp_path):
    run = _run(_config(tmp_path, "never", gate_min_cycles=1000))
    run_gated_loop(run, tmp_path / "out")
    gate = json.loads((tmp_path / "out" / "iter0" / "gate.json").read_text())
    assert gate["simulated"] == gate["planned"] and not gate["stopped_early"]


def test_kill_and_resume_gives_the_same_stopping_point_and_results(reference, tmp_path):
    _, expected = reference
    config = _config(tmp_path, "killed")
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "analysis", "gated-loop", str(REPO / "config" / "config.yaml"),
                             str(SWIMMER), str(config), "--out", str(out)], cwd=REPO, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    first = out / "iter0" / "records" / "train00.h5"
    while not first.exists():  # kill as soon as the first simulation is stored
        assert proc.poll() is None, "the loop ended before its first simulation was written"
        time.sleep(0.01)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (out / "events.json").exists(), "the loop finished before the kill; the test proves nothing"
    run_gated_loop(_run(config), out)  # the rerun: every simulation written before the kill is a cache hit
    got = _results(out)
    assert got.keys() == expected.keys()
    for key in expected:
        if key.endswith("records") or key == "events" or "gate" in key or "verify" in key or "optimum" in key:
            assert got[key] == expected[key], key
    notes = [json.loads(p.read_text()) for p in (out / "iter0" / "records").glob("train00.json")]
    assert notes and notes[0]["cache_hit"]


def test_exact_rebase_keeps_the_predictions_and_zeroth_keeps_only_the_intercept(swimmer_dataset):
    # a quarter of the default filter samples: the identities hold for any fit, at a quarter of the cost
    run = resolve_runs({"model": {"estimator": "rls", "rls_samples_per_cycle": 120}})["main"]
    model = chained_model_from_config(run["model"]).fit(swimmer_dataset["train_samples"])
    test = swimmer_dataset["test_samples"]
    before = model.actuator_.predict(test), model.locomotion_.predict(test)
    import copy

    exact, zeroth = copy.deepcopy(model), copy.deepcopy(model)
    centre = np.array([25.0, 60.0, 5.0, 0.2])
    rebase_chained(exact, centre, "symmetric", 50.0, "exact")
    rebase_chained(zeroth, centre, "symmetric", 50.0, "zeroth")
    np.testing.assert_allclose(exact.actuator_.predict(test), before[0], rtol=0, atol=1e-10 * np.abs(before[0]).max())
    # the locomotion model's terms are smoothed across phase about theta(phi): equal to the smoothing error
    assert np.abs(exact.locomotion_.predict(test) - before[1]).max() < 2e-3 * np.abs(before[1]).max()
    np.testing.assert_allclose(zeroth.locomotion_.window_coef_[:, 0], exact.locomotion_.window_coef_[:, 0],
                               rtol=1e-8, atol=1e-12 * np.abs(exact.locomotion_.window_coef_).max())
    np.testing.assert_array_equal(zeroth.locomotion_.window_coef_[:, 1:], model.locomotion_.window_coef_[:, 1:])
    for part in (exact.actuator_, exact.locomotion_):
        for P in part.covariance_:
            np.linalg.cholesky(P)


def test_the_command_names_an_unknown_run_and_exits_2(tmp_path, caplog):
    from analysis.pipeline.cli import main

    code = main(["gated-loop", str(REPO / "config" / "config.yaml"), str(SWIMMER), str(_config(tmp_path, "cli")),
                 "--run", "other",
                 "--out", str(tmp_path / "out")])
    assert code == 2
    assert "--run 'other' is not an active run of the config; active runs are ['main']" in caplog.text
    assert not (tmp_path / "out").exists()


def test_loop_settings_leave_out_the_keys_that_do_not_act():
    """The sample-efficiency benchmark's key: adaptive-only and gate keys do not change a batch loop's settings."""
    batch = loop_settings(resolve_runs({})["main"])
    assert batch == loop_settings(resolve_runs({"model": {"lambda_rls": 0.7, "rls_samples_per_cycle": 960},
                                                "sampling": {"gate_min_cycles": 7}})["main"])
    assert "lambda_rls" not in batch["model"] and "stop_at_gamma" not in batch["sampling"]
    assert batch != loop_settings(resolve_runs({"model": {"window_width": 3.0}})["main"])
    rls = loop_settings(resolve_runs({"model": {"estimator": "rls"}})["main"])
    assert rls["model"]["estimator"] == "rls" and rls["model"]["rls_samples_per_cycle"] == 480
    assert rls != loop_settings(resolve_runs({"model": {"estimator": "rls", "rls_samples_per_cycle": 960}})["main"])
    gated = loop_settings(resolve_runs({"model": {"estimator": "rls"}, "sampling": {"stop_at_gamma": 0.5}})["main"])
    assert gated["sampling"]["stop_at_gamma"] == 0.5 and gated["sampling"]["gate_min_cycles"] == 5
