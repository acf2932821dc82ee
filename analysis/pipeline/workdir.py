"""A scratch folder holding this checkout's workflow (Snakefile, workflow/, config/), for tests and benchmarks."""

from __future__ import annotations

import shutil
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def copy_workflow(workdir: Path) -> None:
    """Copy the Snakefile, ``workflow/`` and ``config/`` of this checkout into ``workdir`` (overwriting).

    Raises
    ------
    FileNotFoundError
        If the package is not installed from a checkout (``pip install -e .``): there is no workflow beside it.
    """
    if not (REPO / "Snakefile").is_file():
        raise FileNotFoundError(f"no Snakefile in {REPO}: copy_workflow needs gelcrawl installed from a checkout "
                                f"(pip install -e .)")
    for name in ("Snakefile", "workflow", "config"):
        src, dst = REPO / name, workdir / name
        if src.is_dir():
            shutil.copytree(src, dst, dirs_exist_ok=True)
        else:
            shutil.copy(src, dst)
