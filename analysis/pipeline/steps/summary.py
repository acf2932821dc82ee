"""The summary rules' steps: the run summary, the sweep summary and the report's first page."""

from __future__ import annotations

import logging
from pathlib import Path

from analysis.cycle.box import Box
from analysis.features.extract import read_features
from analysis.pipeline.steps import by_iteration
from analysis.optimise.objective import Objective
from analysis.report.render import (
    render_front_page,
    render_html,
    render_markdown,
    render_sweep,
    render_sweep_html,
)
from analysis.report.results import FineCheck, IterationMetrics, Optimum, Verification
from analysis.report.summary import RunSummary, iteration_summary
from fea.core.atomic import read_json, write_json_atomic, write_text_atomic

__all__ = ["write_run_summary", "write_sweep_summary", "write_report_front"]

log = logging.getLogger(__name__)


def write_run_summary(run: dict, objective: Objective, features: list[str], notes: list[str], metrics: list[str],
                      boxes: list[str], optima: list[str], verifications: list[str], out_json: str | Path,
                      out_md: str | Path, out_html: str | Path | None = None,
                      fine_check: str | Path | None = None) -> RunSummary:
    """Summarise every iteration of a run into ``summary.json``, ``summary.md`` and (if given) ``summary.html``.

    ``run`` holds the run's ``run`` (name), ``plant`` and ``seed``; ``objective`` its lambda and
    parameterisation. Every list holds paths inside ``iter<k>/`` folders; ``features`` are the
    sampled simulations, ``notes`` the provenance of all simulations. ``fine_check`` is the run's
    ``fine_check.json``, if it has one.
    """
    f, n, m, b, o, v = (by_iteration(x) for x in (features, notes, metrics, boxes, optima, verifications))
    iterations = {k: iteration_summary([read_features(p) for p in f[k]], [read_json(p) for p in n[k]],
                                       IterationMetrics.read(m[k][0]), Box.from_json(b[k][0]), Optimum.read(o[k][0]),
                                       Verification.read(v[k][0]))
                  for k in sorted(f)}
    summary = RunSummary.of(run, objective, iterations, None if fine_check is None else FineCheck.read(fine_check))
    summary.write(out_json, indent=2)
    write_text_atomic(out_md, render_markdown(summary))
    if out_html is not None:
        write_text_atomic(out_html, render_html(summary))
    fin = summary.final
    log.info("run %s: final verified F %.4f, dx %.4f %%BL, the %s of iteration %d", summary.run, fin.F_verified,
             fin.dx_verified_percent, fin.source, fin.iteration)
    return summary


def write_sweep_summary(summaries: list[str], out_json: str | Path, out_md: str | Path,
                        out_html: str | Path | None = None) -> None:
    """Compare the runs of a sweep (JSON, Markdown and, if given, HTML)."""
    docs = [RunSummary.read(p) for p in summaries]
    doc, text = render_sweep(docs)
    write_json_atomic(out_json, doc)
    write_text_atomic(out_md, text)
    if out_html is not None:
        write_text_atomic(out_html, render_sweep_html(docs))


def write_report_front(summaries: list[str], description: str | Path, out: str | Path) -> None:
    """Write the report's first page (reStructuredText): each run's final optimum, then the workflow description.

    Parameters
    ----------
    summaries : list of str
        Paths of the runs' ``summary.json``.
    description : str or Path
        The workflow description (``workflow/report/workflow.rst``).
    out : str or Path
        The page to write (``results/report.rst``; the Snakefile's ``report:`` uses it once it exists).
    """
    write_text_atomic(out, render_front_page([RunSummary.read(p) for p in summaries], Path(description).read_text()))
