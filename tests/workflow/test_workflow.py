"""The Snakemake workflow, run in a subprocess on the tiny test config."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from fea.core.record import read_record
from fea.plants.hydrogel import HydrogelSettings

REPO = Path(__file__).resolve().parents[2]
SNAKEMAKE = [sys.executable, "-m", "snakemake"]
pytestmark = pytest.mark.workflow


def snakemake(workdir, *args, configs=("config/test.yaml",)):
    cmd = SNAKEMAKE + ["--workflow-profile", "workflow/profiles/default", *(["--configfile", *configs] if configs else []),
                       *args]
    return subprocess.run(cmd, cwd=workdir, capture_output=True, text=True)


def results_part(summary: dict) -> dict:
    """Everything in a summary that depends only on config and seed (not on cache hits or timing)."""
    return {"final": summary["final"], "iterations": {k: v["results"] for k, v in summary["iterations"].items()}}


def simulate_log_lines(workdir):
    return "".join(p.read_text() for p in (workdir / "logs/main").glob("iter*/simulate_*.log"))


def test_dry_run_plans_every_simulation(workdir):
    out = snakemake(workdir, "-n", "--quiet", "host")  # the profile's quiet list hides the job table
    assert out.returncode == 0, out.stderr
    counts = dict(line.split() for line in (out.stdout + out.stderr).splitlines()
                  if line.split()[:1] in (["simulate"], ["simulate_check"]) and len(line.split()) == 2)
    # 2 iterations x (2 train + 1 test) sampled, and 2 optima + the iteration-0 box centre checked
    assert counts == {"simulate": "6", "simulate_check": "3"}, counts


def assert_quiet_console(out):
    """The default profile's console: no per-job blocks or reason lists, one progress line per iteration."""
    lines = (out.stdout + out.stderr).splitlines()
    progress = [line for line in lines if line.startswith("run main iteration ")]
    assert [line.split(", best")[0] for line in progress] == [
        "run main iteration 1/2: 5/9 simulations done (0 cache hits)",
        "run main iteration 2/2: 9/9 simulations done (0 cache hits)",
    ], progress
    assert all(" best verified F " in line for line in progress), progress
    assert not any("reason:" in line or line.startswith(("rule ", "localrule ")) for line in lines)
    assert len(lines) < 100, len(lines)


@pytest.mark.xdist_group("tiny_run")
def test_tiny_run_loops_resumes_and_reuses_the_cache(tiny_run):
    workdir, first = tiny_run  # a copy of the first run, made from an empty folder
    assert_quiet_console(first)
    summary = json.loads((workdir / "results/main/summary.json").read_text())
    assert list(summary["iterations"]) == ["0", "1"]
    it0, it1 = summary["iterations"]["0"], summary["iterations"]["1"]
    assert it0["results"]["sampled"]["cycles_simulated"] == 12 and it0["results"]["sampled"]["cycles_measured"] == 9
    assert it0["execution"]["cache"] == {"hits": 0, "misses": 5}
    box0, box1 = it0["results"]["box"], it1["results"]["box"]
    for name, (lo, hi) in box1.items():  # the shrunk box: 65 % of the width, inside the full range
        assert hi - lo == pytest.approx(0.65 * (box0[name][1] - box0[name][0]))
        assert box0[name][0] - 1e-9 <= lo and hi <= box0[name][1] + 1e-9
    assert "margin_over_centre_F" in summary["final"]
    for plot in ("cycles", "tube", "phase_error", "displacement", "box_and_optimum"):
        assert (workdir / f"results/main/plots/{plot}.png").stat().st_size > 1000

    again = snakemake(workdir)
    assert again.returncode == 0 and "Nothing to be done" in again.stdout + again.stderr

    shutil.rmtree(workdir / "results")
    shutil.rmtree(workdir / "logs")
    third = snakemake(workdir)
    assert third.returncode == 0, third.stderr
    rerun = json.loads((workdir / "results/main/summary.json").read_text())
    assert results_part(rerun) == results_part(summary)
    assert all(it["execution"]["cache"]["misses"] == 0 for it in rerun["iterations"].values())
    logs = simulate_log_lines(workdir)
    assert logs.count("INFO fea.cache: cache hit") == 9 and "cache miss" not in logs

    # A new lambda changes the optimisation only: iteration 0 simulates nothing new.
    (workdir / "lam.yaml").write_text("optimisation:\n  lambda_percent_per_h: 0.2\n")
    shutil.rmtree(workdir / "logs")
    fourth = snakemake(workdir, configs=("config/test.yaml", "lam.yaml"))
    assert fourth.returncode == 0, fourth.stderr
    changed = json.loads((workdir / "results/main/summary.json").read_text())
    assert changed["lambda_percent_per_h"] == 0.2
    before, after = (x["iterations"]["0"]["results"]["sampled"] for x in (summary, changed))
    assert after["dx_percent_per_cycle"] == before["dx_percent_per_cycle"]  # the same simulations
    assert after["best_F"] != before["best_F"]  # scored with the new lambda
    # no sampled simulation of iteration 0 (nor its box centre) runs again: only the new optimum's check
    ran = sorted(p.stem for p in (workdir / "logs/main/iter0").glob("simulate_*.log"))
    assert ran == ["simulate_optimum"], ran
    assert "fit" not in [p.stem for p in (workdir / "logs/main/iter0").glob("*.log")]

    check = subprocess.run([sys.executable, "-m", "fea", "check-cache", "--cache", ".test-cache"],
                           cwd=workdir, capture_output=True, text=True)
    assert check.returncode == 0, check.stdout


@pytest.mark.xdist_group("tiny_run")
def test_kill_harness_trial_is_identical(tiny_run_once, tmp_path):
    """python -m benchmarks.tools.kill_test: a random SIGKILL of the tiny main job, resumed as the README says.

    One trial here, against the session's clean tiny run; the harness's own default is 20 (README, "Resume").
    """
    reference, _, reference_s = tiny_run_once
    out = subprocess.run([sys.executable, "-m", "benchmarks.tools.kill_test", "--trials", "1",
                          "--configfile", "config/test.yaml", "--workdir", str(tmp_path / "w"),
                          "--reference", str(reference), "--clean-run-s", str(reference_s),
                          "--max-fraction", "0.7", "--json", str(tmp_path / "kill.json")],
                         cwd=REPO, capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stdout + out.stderr
    assert out.stdout.strip().splitlines()[-1] == "trials 1, identical 1, corrupt 0, failed 0", out.stdout
    doc = json.loads((tmp_path / "kill.json").read_text())
    assert [r["verdict"] for r in doc["rows"]] == ["identical"]
    assert all(r["resume_returncode"] == 0 and r["cache_invalid"] == [] for r in doc["rows"])
    # the kill interrupted the run: the resume had jobs left to run
    assert all(r["resume_had_work"] for r in doc["rows"]), doc["rows"]


# Three bad inputs run through Snakemake itself: each must stop it before any job.
# Other bad configs: tests/workflow/test_config_errors.py.
SNAKEMAKE_BAD_CONFIGS = [
    ("plant: crawler\ncrawler:\n  linker_thickness_m: 5.0e-4\n",
     "crawler geometry: the linker reaches y = 0.00055 m (linker_height_m + linker_thickness_m)"),
    ("waveform:\n  parameterisation: six\n  full_ranges:\n    eta_heat: [0.01, 1.0]\n",
     "'waveform.full_ranges.eta_heat.0': 0.01 is less than the minimum of 0.03125; expected a finite number in "
     "[0.03125, 1]"),
    ("plant: crawler\ncrawler:\n  linker_hieght_m: 1.0e-4\n", "unknown config key 'crawler.linker_hieght_m'"),
]
def test_raised_limits_reach_every_simulation_job(workdir):
    """A config that raises limits: runs its jobs with them (python -m fea simulate --max-dofs, --max-memory-gib)."""
    (workdir / "limits.yaml").write_text("limits:\n  max_dofs: 60000\n  max_memory_gib: 1.75\n")
    out = snakemake(workdir, "-n", "-p", "--quiet", "host", configs=("config/test.yaml", "limits.yaml"))
    assert out.returncode == 0, out.stderr
    commands = [line for line in (out.stdout + out.stderr).splitlines() if "-m analysis simulation-job" in line]
    assert len(commands) == 9  # 2 iterations x 3 sampled + 2 optima + the centre (test_dry_run_plans_every_simulation)
    assert all("--max-dofs 60000 --max-memory-gib 1.75" in line for line in commands), commands[:1]


@pytest.mark.parametrize("extra, message", SNAKEMAKE_BAD_CONFIGS)
def test_bad_config_fails_before_any_job(workdir, extra, message):
    (workdir / "bad.yaml").write_text(extra)
    out = snakemake(workdir, configs=("config/test.yaml", "bad.yaml"))
    assert out.returncode != 0
    assert message in out.stdout + out.stderr
    assert not (workdir / "results").exists()


def test_sweep_example_plans_three_runs(workdir):
    out = snakemake(workdir, "-n", "--quiet", "host", configs=("config/test.yaml", "config/sweep.example.yaml"))
    assert out.returncode == 0, out.stderr
    text = out.stdout + out.stderr
    for run in ("lambda_low", "lambda_high", "windows_24"):
        assert f"results/{run}/summary.json" in text
    assert "results/main/summary.json" not in text
    assert "results/sweep_summary.json" in text


def test_the_tiny_crawler_config_plans_every_simulation(workdir):
    """plant: crawler on the six-parameter waveform: the same plan as the swimmer's tiny config."""
    out = snakemake(workdir, "-n", "--quiet", "host", configs=("config/test.yaml", "config/test_crawler.yaml"))
    assert out.returncode == 0, out.stderr
    counts = dict(line.split() for line in (out.stdout + out.stderr).splitlines()
                  if line.split()[:1] in (["simulate"], ["simulate_check"]) and len(line.split()) == 2)
    assert counts == {"simulate": "6", "simulate_check": "3"}, counts


def test_the_crawler_main_job_plans_the_dissertation_budget(workdir):
    """config/config.yaml, the crawler: 4 iterations x (10 + 2) sampled, 4 optima + the centre checked."""
    out = snakemake(workdir, "-n", "--quiet", "host", configs=())
    assert out.returncode == 0, out.stderr
    counts = dict(line.split() for line in (out.stdout + out.stderr).splitlines()
                  if line.split()[:1] in (["simulate"], ["simulate_check"], ["simulate_fine"], ["crawler_figures"])
                  and len(line.split()) == 2)
    # the fine check: the answer and the iteration-0 centre again on two finer meshes
    assert counts == {"simulate": "48", "simulate_check": "5", "simulate_fine": "4", "crawler_figures": "1"}, counts


def test_hydrogel_plant_runs_the_tiny_config(workdir):
    """plant: hydrogel with a hydrogel: section (generated from HydrogelSettings) runs every step.

    One iteration: the loop between iterations is the swimmer's test above, and the plant does not touch it.
    """
    (workdir / "one.yaml").write_text("optimisation:\n  iterations: 1\n")
    out = snakemake(workdir, configs=("config/test.yaml", "config/test_hydrogel.yaml", "one.yaml"))
    assert out.returncode == 0, out.stderr
    settings = yaml.safe_load((workdir / "results/main/plant_settings.yaml").read_text())
    assert settings == {**HydrogelSettings().to_mapping(), "problem": "bilayer", "nx": 2, "ny_active": 1,
                        "ny_passive": 1}
    record = read_record(workdir / "results/main/iter0/records/train00.h5")
    assert record.plant == "hydrogel" and record.shape.shape[1] == 3  # two layer areas and the curvature
    summary = json.loads((workdir / "results/main/summary.json").read_text())
    assert summary["plant"] == "hydrogel" and list(summary["iterations"]) == ["0"]
    final = summary["final"]
    # held at mid-length, the bilayer bends but does not move: F = -lambda t_cycle, lambda = 0.05 %BL/h
    assert abs(final["dx_verified_percent"]) < 1e-9
    t_cycle = final["params"]["t_cycle"]
    assert final["F_verified"] == pytest.approx(-0.05 * t_cycle, abs=1e-9)
    for plot in ("cycles", "tube", "phase_error", "displacement", "box_and_optimum"):
        assert (workdir / f"results/main/plots/{plot}.png").stat().st_size > 1000
