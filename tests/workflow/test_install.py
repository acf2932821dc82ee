"""A non-editable install (``pip install .`` into a fresh venv) runs the swimmer job from a copy of the config and
makes the README's HTML report: the schema ships as package data, and the report's dependencies come with the install.
"""

import os
import shutil
import subprocess
import sys

import pytest

from analysis.pipeline.workdir import REPO, copy_workflow

pytestmark = [pytest.mark.workflow, pytest.mark.xdist_group("install")]


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """A fresh venv with gelcrawl installed from the repository, not editable: its python."""
    root = tmp_path_factory.mktemp("install")
    source = root / "src"  # a copy: pip builds in the source folder, which must stay clean
    shutil.copytree(REPO, source, ignore=shutil.ignore_patterns(".git", ".venv", "build", "*.egg-info", "__pycache__",
                                                                 "results", "logs", "cache", ".test-cache", ".snakemake"))
    venv = root / "v"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    python = venv / "bin" / "python"
    out = subprocess.run([str(python), "-m", "pip", "install", "--quiet", str(source)], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-3000:]
    return python


def test_a_non_editable_install_runs_the_swimmer_job_and_makes_the_report(installed, tmp_path):
    workdir = tmp_path / "run"
    workdir.mkdir()
    copy_workflow(workdir)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PATH"] = f"{installed.parent}{os.pathsep}{env['PATH']}"
    where = subprocess.run([str(installed), "-c", "import analysis.pipeline.config.schema as s; print(s.__file__)"],
                           cwd=workdir, env=env, capture_output=True, text=True, check=True).stdout.strip()
    assert "site-packages" in where and str(REPO) not in where, where  # the installed copy, not a source tree
    snakemake = [str(installed), "-m", "snakemake", "--workflow-profile", "workflow/profiles/default",
                 "--configfile", "config/test.yaml"]
    run = subprocess.run(snakemake, cwd=workdir, env=env, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr[-3000:]
    assert (workdir / "results/main/summary.json").is_file()
    report = subprocess.run(snakemake + ["--report", "report.html"], cwd=workdir, env=env, capture_output=True,
                            text=True)
    assert report.returncode == 0, report.stderr[-3000:]
    assert (workdir / "report.html").stat().st_size > 100_000
