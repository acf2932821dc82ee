"""One rule file per step of the data flow, each with its module of analysis/pipeline/steps/ and a row in
docs/design.md's table of the steps."""

import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
STEPS = ["box", "sample", "simulate", "fit", "optimise", "verify", "acquire", "fine_check", "summary", "plots"]


def test_rule_files_are_the_steps():
    files = sorted(p.stem for p in (REPO / "workflow/rules").glob("*.smk"))
    assert files == sorted(STEPS + ["common"])
    includes = re.findall(r'^include: "workflow/rules/(\w+)\.smk"', (REPO / "Snakefile").read_text(), re.M)
    assert includes == ["common"] + STEPS  # in data-flow order
    modules = sorted(p.stem for p in (REPO / "analysis/pipeline/steps").glob("*.py") if p.stem != "__init__")
    assert modules == sorted(STEPS)
    design = (REPO / "docs/design.md").read_text()
    for step in STEPS:
        assert f"| {step} | `workflow/rules/{step}.smk` | `analysis/pipeline/steps/{step}.py` |" in design


def test_every_workflow_script_calls_the_steps_module_of_its_rule():
    """A script of rule file R imports its step from analysis.pipeline.steps.R (and log_to from the package)."""
    for rule_file in (REPO / "workflow/rules").glob("*.smk"):
        for script in re.findall(r'script:\s*"\.\./scripts/(\w+)\.py"', rule_file.read_text()):
            text = (REPO / "workflow/scripts" / f"{script}.py").read_text()
            modules = set(re.findall(r"^from analysis\.pipeline\.steps\.(\w+) import", text, re.M))
            assert modules == {rule_file.stem}, (script, rule_file.stem, modules)


def test_each_rule_lives_in_its_steps_file():
    rules = {p.stem: re.findall(r"^rule (\w+):", p.read_text(), re.M) for p in (REPO / "workflow/rules").glob("*.smk")}
    assert rules["box"] == ["box"] and rules["sample"] == ["sample"] and rules["optimise"] == ["optimise"]
    assert rules["verify"] == ["periodic_schedule", "verify"] and rules["acquire"] == ["acquire"]
    assert rules["simulate"] == ["plant_settings", "simulate", "simulate_check"]
    assert rules["common"] == []
    assert rules["fit"] == ["fit"] and re.findall(r"^checkpoint (\w+):", (REPO / "workflow/rules/fit.smk").read_text(),
                                                   re.M) == ["fit_adaptive"]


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
    n_rules = sum(len(re.findall(r"^(?:rule|checkpoint) \w+:", p.read_text(), re.M))
                  for p in (REPO / "workflow/rules").glob("*.smk"))
    assert titles == ["Specify a conda environment or container for each rule."] * n_rules, titles
