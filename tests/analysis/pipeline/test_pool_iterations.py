"""model.pool_iterations: iteration k's model is fitted on the training simulations of iterations 0..k."""

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from analysis.model.io import load_model
from analysis.pipeline.config import load_config_files, resolve_runs
from analysis.pipeline.steps.fit import fit_iteration
from analysis.pipeline.workdir import copy_workflow

REPO = Path(__file__).resolve().parents[3]

TINY = {
    "sampling": {"train_simulations": 2, "test_simulations": 1, "cycles_per_simulation": 3, "warmup_cycles": 1},
    "model": {"n_windows": 8, "coefficient_order": 3, "cv_folds": 3, "pool_iterations": True},
    "optimisation": {"iterations": 2, "random_starts": 1, "verify_cycles": 2},
}


@pytest.fixture(scope="module")
def pooled_run(tmp_path_factory):
    """The tiny pooled swimmer loop, run by the workflow up to iteration 1's fit."""
    import subprocess
    import sys

    tmp = tmp_path_factory.mktemp("pooled")
    copy_workflow(tmp)
    (tmp / "pool.yaml").write_text(yaml.safe_dump(TINY))
    out = subprocess.run([sys.executable, "-m", "snakemake", "--workflow-profile", "workflow/profiles/default",
                          "results/main/iter1/metrics.json", "--cores", "1", "--configfile", "config/swimmer.yaml",
                          "pool.yaml"], cwd=tmp, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr[-3000:]
    run = resolve_runs(load_config_files([tmp / "config" / "config.yaml", tmp / "config" / "swimmer.yaml",
                                          tmp / "pool.yaml"]))["main"]
    return tmp, run


def test_iteration_one_is_fitted_on_both_iterations_training_simulations(pooled_run):
    tmp, _ = pooled_run
    m0 = json.loads((tmp / "results/main/iter0" / "metrics.json").read_text())
    m1 = json.loads((tmp / "results/main/iter1" / "metrics.json").read_text())
    assert m0["train_sims"] == ["iter0/train00", "iter0/train01"]
    assert m1["train_sims"] == ["iter0/train00", "iter0/train01", "iter1/train00", "iter1/train01"]
    assert m1["train_simulations"] == 4 and m1["train_cycles"] == 2 * m0["train_cycles"] == 12  # 3 cycles after the warm-up each


def test_the_pooled_model_is_not_the_one_of_the_iteration_alone(pooled_run):
    """The pooled fit differs from a fit on iteration 1 alone, and equals a refit on the pooled list."""
    tmp, run = pooled_run
    out = tmp / "results/main"
    feats = lambda k: [str(out / f"iter{k}" / "features" / f"train0{j}.h5") for j in range(2)]  # noqa: E731
    test = [str(out / "iter1" / "features" / "test00.h5")]
    fit_iteration(feats(1), test, run["model"], tmp / "alone.h5", tmp / "alone.json")
    fit_iteration(feats(0) + feats(1), test, run["model"], tmp / "again.h5", tmp / "again.json")
    pooled, alone, again = (load_model(p) for p in (out / "iter1" / "model.h5", tmp / "alone.h5", tmp / "again.h5"))
    x = pooled.actuator_.window_coef_
    assert np.array_equal(x, again.actuator_.window_coef_)
    assert x.shape == alone.actuator_.window_coef_.shape
    assert np.max(np.abs(x - alone.actuator_.window_coef_)) > 1e-6 * np.max(np.abs(x))


def test_the_workflow_fit_rule_takes_every_earlier_iterations_training_features(tmp_path):
    import subprocess
    import sys

    copy_workflow(tmp_path)
    (tmp_path / "pool.yaml").write_text("model:\n  pool_iterations: true\n")
    out = subprocess.run([sys.executable, "-m", "snakemake", "--workflow-profile", "workflow/profiles/default",
                          "--configfile", "config/test.yaml", "pool.yaml", "-n", "--quiet", "host"], cwd=tmp_path,
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    lines = (out.stdout + out.stderr).splitlines()
    inputs = {}
    for i, line in enumerate(lines):
        if line.strip() == "rule fit:":
            files = lines[i + 1].split("input:")[1].split(", ")
            inputs[files[-1].split("/")[2]] = [f.strip() for f in files]
    f = "results/main/iter{}/features/{}.h5"
    assert inputs["iter0"] == [f.format(0, "train00"), f.format(0, "train01"), f.format(0, "test00")]
    assert inputs["iter1"] == [f.format(0, "train00"), f.format(0, "train01"), f.format(1, "train00"),
                               f.format(1, "train01"), f.format(1, "test00")]
