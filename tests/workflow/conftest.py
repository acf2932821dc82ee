"""Workflow copies for the workflow tests, and one finished tiny run (config/test.yaml) they can start from."""

import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from analysis.pipeline.workdir import copy_workflow as _copy_workflow

REPO = Path(__file__).resolve().parents[2]
SNAKEMAKE = [sys.executable, "-m", "snakemake"]




def copy_workflow(workdir: Path) -> Path:
    """:func:`analysis.pipeline.workdir.copy_workflow` into ``workdir`` (created if missing); returns ``workdir``."""
    workdir.mkdir(parents=True, exist_ok=True)
    _copy_workflow(workdir)
    return workdir


@pytest.fixture
def workdir(tmp_path):
    """A fresh copy of the workflow in ``tmp_path``."""
    return copy_workflow(tmp_path)


@pytest.fixture(scope="session")
def tiny_run_once(tmp_path_factory):
    """The tiny config run once from an empty folder: ``(workdir, completed process, wall time in s)``.

    Every test that uses it errors here if that run failed. Do not modify ``workdir``: copy it
    (the ``copy_tiny_run`` fixture).
    """
    workdir = copy_workflow(tmp_path_factory.mktemp("tiny_run"))
    start = time.perf_counter()
    out = subprocess.run(SNAKEMAKE + ["--workflow-profile", "workflow/profiles/default", "--configfile",
                                      "config/test.yaml"], cwd=workdir, capture_output=True, text=True)
    wall_s = time.perf_counter() - start
    assert out.returncode == 0, out.stderr[-3000:]
    return workdir, out, wall_s


@pytest.fixture(scope="session")
def copy_tiny_run(tiny_run_once):
    """``copy_tiny_run(dest)``: a copy of the finished tiny run at ``dest`` (files, cache, Snakemake's metadata)."""
    def copy(dest: Path) -> Path:
        shutil.copytree(tiny_run_once[0], dest, symlinks=True)  # copy2: the mtimes Snakemake compares come along
        return dest
    return copy


@pytest.fixture
def tiny_run(tiny_run_once, copy_tiny_run, tmp_path):
    """``(copy of the finished tiny run, its completed process)``, to carry on from."""
    return copy_tiny_run(tmp_path / "run"), tiny_run_once[1]
