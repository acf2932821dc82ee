"""The workflow's steps: one module per rule file of ``workflow/rules/``.

Every workflow script and CLI command calls one function of them. A function takes paths and config values, reads its inputs, calls
the numerics of the other modules (pure functions of arrays and objects) and
writes its outputs atomically (:mod:`fea.core.atomic`); nothing else in
``analysis`` knows the workflow's file layout. The modules follow the data
flow (box, sample, simulate, fit, optimise, verify, summary, plots), and each
imports only what its rule needs, so a simulation job does not pay for the
fit's scikit-learn or the plots' matplotlib.
"""

from __future__ import annotations

import logging
import re
from pathlib import Path

__all__ = ["log_to", "by_iteration"]

log = logging.getLogger(__name__)


def log_to(path: str | Path) -> None:
    """Send this process's log lines, and its warnings, to ``path`` (workflow scripts call this first)."""
    logging.basicConfig(filename=path, filemode="w", level=logging.INFO, force=True,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    logging.captureWarnings(True)


def by_iteration(paths: list[str]) -> dict[int, list[str]]:
    """Group result paths by the ``iter<k>`` folder they lie in: ``{k: [paths]}``."""
    grouped: dict[int, list[str]] = {}
    for p in paths:
        m = re.search(r"[/\\]iter(\d+)[/\\]", str(p))
        if m is None:
            raise ValueError(f"path {p} carries no iter<k> folder")
        grouped.setdefault(int(m.group(1)), []).append(str(p))
    return grouped
