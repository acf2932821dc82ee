"""Shared helper of the workflow benchmarks: a scratch folder holding the workflow (run them as scripts)."""

from __future__ import annotations

import shutil
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def copy_workflow(workdir: Path) -> None:
    """Copy the Snakefile, ``workflow/`` and ``config/`` of this checkout into ``workdir`` (overwriting)."""
    for name in ("Snakefile", "workflow", "config"):
        src, dst = REPO / name, workdir / name
        if src.is_dir():
            shutil.copytree(src, dst, dirs_exist_ok=True)
        else:
            shutil.copy(src, dst)
