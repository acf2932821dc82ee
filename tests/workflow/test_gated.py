"""Gamma-gated sampling in the workflow (checkpoint fit_adaptive): it stops early, deterministically, and a rerun
after a kill gives the same stopping point and results."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from analysis.pipeline.workdir import copy_workflow

pytestmark = pytest.mark.workflow

SNAKEMAKE = [sys.executable, "-m", "snakemake", "--workflow-profile", "workflow/profiles/default", "--cores", "1",
             "--configfile", "config/swimmer.yaml", "gated.yaml"]

TINY = {
    "sampling": {"train_simulations": 4, "test_simulations": 1, "cycles_per_simulation": 3, "warmup_cycles": 1,
                 "stop_at_gamma": 0.5, "gate_min_cycles": 3},
    "model": {"estimator": "rls", "n_windows": 8, "coefficient_order": 3},
    "optimisation": {"iterations": 2, "random_starts": 1, "verify_cycles": 2},
}


def _workdir(path: Path, **sampling) -> Path:
    copy_workflow(path)
    doc = json.loads(json.dumps(TINY))
    doc["sampling"].update(sampling)
    (path / "gated.yaml").write_text(yaml.safe_dump(doc))
    return path


def _snakemake(workdir: Path) -> None:
    out = subprocess.run(SNAKEMAKE, cwd=workdir, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr[-3000:]


def _results(workdir: Path) -> dict:
    folder = workdir / "results" / "main"
    out = {}
    for it in sorted(folder.glob("iter*")):
        for name in ("gate.json", "verify.json", "samples.json", "box.json"):
            out[f"{it.name}/{name}"] = json.loads((it / name).read_text())
        opt = json.loads((it / "optimum.json").read_text())
        opt.pop("wall_time_s")
        out[f"{it.name}/optimum.json"] = opt
        out[f"{it.name}/records"] = sorted(p.name for p in (it / "records").glob("*.h5"))
    summary = json.loads((folder / "summary.json").read_text())
    out["summary"] = {"final": summary["final"], "iterations": {k: v["results"] for k, v in summary["iterations"].items()}}
    return out


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    workdir = _workdir(tmp_path_factory.mktemp("gated_ref"))
    _snakemake(workdir)
    return workdir, _results(workdir)


def test_the_gate_stops_each_iteration_early_and_only_its_simulations_run(reference):
    workdir, res = reference
    for k in (0, 1):
        gate = res[f"iter{k}/gate.json"]
        assert gate["stopped_early"] and len(gate["simulated"]) < len(gate["planned"]) == 4
        assert min(gate["gamma_actuator"][-1], gate["gamma_locomotion"][-1]) >= 0.5
        assert gate["cycles"] >= 3
        # every simulation before the last one did not pass the gate
        for j in range(len(gate["simulated"]) - 1):
            assert min(gate["gamma_actuator"][j], gate["gamma_locomotion"][j]) < 0.5
        simulated = set(gate["simulated"]) | {"test00", "optimum"} | ({"centre"} if k == 0 else set())
        assert set(p[:-3] for p in res[f"iter{k}/records"]) == simulated
        metrics = json.loads((workdir / f"results/main/iter{k}/metrics.json").read_text())
        assert metrics["train_sims"] == [f"iter{k}/{sim}" for sim in gate["simulated"]]


def test_a_gate_that_never_opens_simulates_the_whole_plan(tmp_path):
    workdir = _workdir(tmp_path, gate_min_cycles=1000)
    _snakemake(workdir)
    gate = json.loads((workdir / "results/main/iter0/gate.json").read_text())
    assert gate["simulated"] == gate["planned"] and not gate["stopped_early"]


def test_kill_and_resume_gives_the_same_stopping_point_and_results(reference, tmp_path):
    _, expected = reference
    workdir = _workdir(tmp_path)
    proc = subprocess.Popen(SNAKEMAKE, cwd=workdir, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    first = workdir / "results/main/iter0/records/train00.h5"
    while not first.exists():  # kill as soon as the first training simulation is stored
        assert proc.poll() is None, "the workflow ended before its first simulation was written"
        time.sleep(0.01)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (workdir / "results/main/summary.json").exists(), "the run finished before the kill"
    subprocess.run(SNAKEMAKE + ["--unlock"], cwd=workdir, capture_output=True, check=True)
    _snakemake(workdir)  # the README's resume: every simulation stored before the kill is a cache hit
    got = _results(workdir)
    assert got.keys() == expected.keys()
    for key in expected:
        assert got[key] == expected[key], key
