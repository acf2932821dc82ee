"""The Snakemake workflow, run in a subprocess on the tiny test config."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SNAKEMAKE = [sys.executable, "-m", "snakemake"]
pytestmark = pytest.mark.workflow


@pytest.fixture
def workdir(tmp_path):
    for name in ("Snakefile", "workflow", "config"):
        src = REPO / name
        (shutil.copytree if src.is_dir() else shutil.copy)(src, tmp_path / name)
    return tmp_path


def snakemake(workdir, *args):
    cmd = SNAKEMAKE + ["--workflow-profile", "workflow/profiles/default", "--configfile", "config/test.yaml", *args]
    return subprocess.run(cmd, cwd=workdir, capture_output=True, text=True)


def test_dry_run_plans_every_simulation(workdir):
    out = snakemake(workdir, "-n")
    assert out.returncode == 0, out.stderr
    text = out.stdout + out.stderr
    # test.yaml: 2 training + 1 test simulation
    assert "simulate" in text
    table = [line.split() for line in text.splitlines() if line.strip().startswith("simulate ")]
    assert table and table[0][1] == "3", table


def test_tiny_run_resumes_from_the_cache(workdir):
    first = snakemake(workdir)
    assert first.returncode == 0, first.stderr
    summary = json.loads((workdir / "results/main/summary.json").read_text())
    it0 = summary["iterations"]["0"]
    assert it0["simulations"] == 3 and it0["cycles_simulated"] == 12 and it0["cycles_measured"] == 9
    assert 0 < it0["model"]["gamma_xi"] <= 1 and 0 < it0["model"]["gamma_r_dot"] <= 1
    assert it0["cache"] == {"hits": 0, "misses": 3}
    assert it0["dx_percent_per_cycle"]["min"] <= it0["dx_percent_per_cycle"]["mean"] <= it0["dx_percent_per_cycle"]["max"]

    again = snakemake(workdir)
    assert again.returncode == 0 and "Nothing to be done" in again.stdout + again.stderr

    shutil.rmtree(workdir / "results")
    third = snakemake(workdir)
    assert third.returncode == 0, third.stderr
    rerun = json.loads((workdir / "results/main/summary.json").read_text())["iterations"]["0"]
    assert rerun["cache"] == {"hits": 3, "misses": 0}
    assert rerun["dx_percent_per_cycle"] == it0["dx_percent_per_cycle"]
    logs = "".join(p.read_text() for p in (workdir / "logs/main/iter0").glob("simulate_*.log"))
    assert logs.count("INFO fea.cache: cache hit") == 3 and "cache miss" not in logs
    check = subprocess.run([sys.executable, "-m", "fea", "check-cache", "--cache", ".test-cache"],
                           cwd=workdir, capture_output=True, text=True)
    assert check.returncode == 0 and json.loads(check.stdout)["valid"] == 3


@pytest.mark.parametrize(
    "extra, message",
    [
        ("sampling:\n  trian_simulations: 3\n", "unknown config key 'sampling.trian_simulations'"),
        ("seed: many\n", "config key 'seed': 'many' is not of type 'integer'"),
        ("waveform:\n  initial_box:\n    T_high: [40, 50]\n", "initial_box for T_high is [40.0, 50.0], outside"),
    ],
)
def test_bad_config_fails_before_any_job(workdir, extra, message):
    (workdir / "bad.yaml").write_text(extra)
    out = snakemake(workdir, "--configfile", "config/test.yaml", "bad.yaml")
    assert out.returncode != 0
    assert message in out.stdout + out.stderr
    assert not (workdir / "results").exists()


def test_sweep_example_plans_three_runs(workdir):
    out = snakemake(workdir, "-n", "--configfile", "config/test.yaml", "config/sweep.example.yaml")
    assert out.returncode == 0, out.stderr
    text = out.stdout + out.stderr
    for run in ("slow_joint", "fast_joint", "narrow_box"):
        assert f"results/{run}/summary.json" in text
    assert "results/main/summary.json" not in text
