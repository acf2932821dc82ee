"""Workflow copies for the workflow tests, and one finished tiny run (config/test.yaml) they can start from."""

import importlib.util
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SNAKEMAKE = [sys.executable, "-m", "snakemake"]


_spec = importlib.util.spec_from_file_location("workdir", REPO / "benchmarks" / "workdir.py")
_workdir = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_workdir)


def copy_workflow(workdir: Path) -> Path:
    """``benchmarks/workdir.copy_workflow`` into ``workdir`` (created if missing); returns ``workdir``."""
    workdir.mkdir(parents=True, exist_ok=True)
    _workdir.copy_workflow(workdir)
    return workdir


@pytest.fixture
def workdir(tmp_path):
    """A fresh copy of the workflow in ``tmp_path``."""
    return copy_workflow(tmp_path)


@pytest.fixture(scope="session")
def tiny_run_once(tmp_path_factory):
    """The tiny config run once from an empty folder: ``(workdir, completed process, wall time in s)``.

    Do not modify ``workdir``: copy it (:func:`tiny_run`).
    """
    workdir = copy_workflow(tmp_path_factory.mktemp("tiny_run"))
    start = time.perf_counter()
    out = subprocess.run(SNAKEMAKE + ["--workflow-profile", "workflow/profiles/default", "--configfile",
                                      "config/test.yaml"], cwd=workdir, capture_output=True, text=True)
    return workdir, out, time.perf_counter() - start


@pytest.fixture
def tiny_run(tiny_run_once, tmp_path):
    """A copy of the finished tiny run (files, cache, Snakemake's metadata and mtimes) to carry on from."""
    source, out, _ = tiny_run_once
    assert out.returncode == 0, out.stderr[-3000:]
    workdir = tmp_path / "run"
    shutil.copytree(source, workdir, symlinks=True)  # copy2: the mtimes Snakemake compares come along
    return workdir, out
