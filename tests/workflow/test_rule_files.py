"""One rule file per step of the data flow, each with its section of analysis/steps.py and a README row."""

import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
STEPS = ["box", "sample", "simulate", "fit", "optimise", "verify", "summary", "plots"]


def test_rule_files_are_the_steps():
    files = sorted(p.stem for p in (REPO / "workflow/rules").glob("*.smk"))
    assert files == sorted(STEPS + ["common"])
    includes = re.findall(r'^include: "workflow/rules/(\w+)\.smk"', (REPO / "Snakefile").read_text(), re.M)
    assert includes == ["common"] + STEPS  # in data-flow order
    sections = re.findall(r"^# --- (\w+)\.smk", (REPO / "analysis/steps.py").read_text(), re.M)
    assert sections == STEPS
    readme = (REPO / "README.md").read_text()
    for step in STEPS:
        assert f"| {step} | `workflow/rules/{step}.smk` |" in readme


def test_each_rule_lives_in_its_steps_file():
    rules = {p.stem: re.findall(r"^rule (\w+):", p.read_text(), re.M) for p in (REPO / "workflow/rules").glob("*.smk")}
    assert rules["box"] == ["box"] and rules["sample"] == ["sample"] and rules["optimise"] == ["optimise"]
    assert rules["verify"] == ["periodic_schedule", "verify"]
    assert rules["simulate"] == ["plant_settings", "simulate", "simulate_check"]
    assert rules["common"] == []


def test_lint_reports_only_the_conda_lint(tmp_path):
    # README, "snakemake --lint": one lint per rule (no conda/container directive, by design) and nothing else
    import shutil
    import subprocess
    import sys

    for name in ("Snakefile", "workflow", "config"):
        src = REPO / name
        (shutil.copytree if src.is_dir() else shutil.copy)(src, tmp_path / name)
    out = subprocess.run([sys.executable, "-m", "snakemake", "--lint"], cwd=tmp_path, capture_output=True, text=True)
    titles = re.findall(r"^    \* (.+?):$", out.stdout + out.stderr, re.M)
    n_rules = sum(len(re.findall(r"^rule \w+:", p.read_text(), re.M)) for p in (REPO / "workflow/rules").glob("*.smk"))
    assert titles == ["Specify a conda environment or container for each rule."] * n_rules, titles
