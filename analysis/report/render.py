"""The run summary's tables and their renderings: ``summary.md``, ``summary.html``, the sweep, the report's page.

Every table reads the run's answer from :attr:`analysis.report.summary.RunSummary.final`,
so each one that says "final" shows the same optimum; :func:`final_table` comes first, and
:func:`render_front_page` puts each run's final optimum on the report's first page.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from html import escape

from analysis.cycle.waveforms import PARAMETERISATIONS
from analysis.report.results import FineCheck, to_mapping
from analysis.report.summary import IterationSummary, RunSummary

__all__ = ["Table", "final_table", "checks_table", "run_tables", "render_markdown", "render_html", "sweep_table",
           "render_sweep", "render_sweep_html", "render_front_page", "GAMMA_TARGET", "DX_AGREEMENT"]


def _param_order(summary: RunSummary) -> tuple[str, ...]:
    """The run's parameter names in their parameterisation's order (JSON files hold them sorted)."""
    return PARAMETERISATIONS.get(summary.parameterisation, ())


def _ordered(mapping: dict, order: tuple[str, ...]) -> list[tuple[str, object]]:
    """The items of ``mapping``: the names in ``order`` first, in that order, then the others sorted."""
    return [(k, mapping[k]) for k in order if k in mapping] + sorted(
        (k, v) for k, v in mapping.items() if k not in order)


def _fmt_params(params: dict, order: tuple[str, ...] = ()) -> str:
    return ", ".join(f"{k}={v:.4g}" for k, v in _ordered(params, order))


def _iterations(summary: RunSummary) -> list[tuple[str, IterationSummary]]:
    """The iterations of a summary in numeric order (JSON sorts "10" before "2"), numbered as text."""
    return [(str(k), it) for k, it in sorted(summary.iterations.items())]


@dataclass(frozen=True)
class Table:
    """A titled table of preformatted cells, rendered as Markdown, HTML or reStructuredText.

    Parameters
    ----------
    title : str
        The table's heading.
    header : tuple of str
        Column names.
    rows : tuple of tuple of str
        One tuple of cells per row, as long as ``header``.
    """

    title: str
    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]


def _intro(summary: RunSummary) -> str:
    return (f"Objective F = dx - lambda t_cycle with lambda = {summary.lambda_percent_per_h} %BL/h; dx is the "
            "forward displacement per cycle in the body frame at each cycle's start, in per cent of body length. "
            "Gamma: one-step improvement over the phase average on held-out simulations (1 is perfect). "
            "Verified values come from simulating the optimum periodically after a warm-up.")


def final_table(summary: RunSummary) -> Table:
    """The run's final optimum (the best verified of any iteration) and its margins over the iteration-0 baselines.

    Parameters
    ----------
    summary : RunSummary
        A run's summary (``summary.json``).

    Returns
    -------
    Table
        Rows of (quantity, value), titled ``Final optimum of run <run>``.
    """
    f, order = summary.final, _param_order(summary)
    acquired = f.source != "optimum"
    rows = [
        ("iteration", f"{f.iteration}" + (f", acquisition {f.source}" if acquired else "")),
        ("cycle parameters", _fmt_params(f.params, order)),
        ("F verified (predicted)", f"{f.F_verified:.4f} ({f.F_pred:.4f}{', the Gaussian process' if acquired else ''})"),
        ("dx verified (predicted), %BL per cycle",
         f"{f.dx_verified_percent:.4f} ({f.dx_pred_percent:.4f}, {_percent(f.dx_rel_error)} apart"
         + (", the Gaussian process)" if acquired else ")")),
        ("margin in F over the best iteration-0 sampled cycle", f"{f.margin_over_best_sampled_F:+.4f}"),
    ]
    if f.margin_over_centre_F is not None:
        rows.append(("margin in F over the verified iteration-0 box centre", f"{f.margin_over_centre_F:+.4f}"))
    note = _extrapolation_note(summary)
    if note:
        rows.append(("warning", note))
    b = f.last
    if b.iteration != f.iteration:
        rows.append(("the last iteration's optimum (verified below this one)",
                     f"iteration {b.iteration}: F verified {b.F_verified:.4f} (predicted {b.F_pred:.4f}), dx "
                     f"verified {b.dx_verified_percent:.4f} %BL (predicted {b.dx_pred_percent:.4f}, "
                     f"{_percent(b.dx_rel_error)} apart; {_fmt_params(b.params, order)})"))
    return Table(f"Final optimum of run {summary.run}", ("quantity", "value"), tuple(rows))


def _percent(fraction: float | None) -> str:
    """A relative error as ``"4.6 %"`` (``"n/a"`` when undefined: nothing moved)."""
    return "n/a" if fraction is None else f"{100 * fraction:.1f} %"


#: The run's own checks (the pipeline's targets): iteration 0's held-out Gamma of both models at
#: least this, and the final optimum's predicted dx within this fraction of the verified one
GAMMA_TARGET = 0.5
DX_AGREEMENT = 0.15


def checks_table(summary: RunSummary) -> Table:
    """Pass/fail of the run's targets: iteration 0's held-out Gammas, the final F against both iteration-0
    baselines, and the final optimum's predicted against its verified dx.

    Parameters
    ----------
    summary : RunSummary
        A run's summary (``summary.json``).

    Returns
    -------
    Table
        Rows of (check, value, result), titled ``Checks of run <run>``; result is ``pass`` or ``FAIL``
        (``n/a`` where the summary lacks the value, e.g. a run without a verified centre).
    """
    f = summary.final
    model = summary.iterations[min(summary.iterations)].results.model
    gamma = min(model.gamma_r_dot, model.gamma_xi)

    def verdict(ok: bool) -> str:
        return "pass" if ok else "FAIL"

    rows = [(f"iteration 0: held-out Gamma r_dot and Gamma xi >= {GAMMA_TARGET}",
             f"{model.gamma_r_dot:.3f} and {model.gamma_xi:.3f}", verdict(gamma >= GAMMA_TARGET)),
            ("final verified F above the best iteration-0 sampled cycle's",
             f"margin {f.margin_over_best_sampled_F:+.4f}", verdict(f.margin_over_best_sampled_F > 0))]
    if f.margin_over_centre_F is not None:
        rows.append(("final verified F above the verified iteration-0 box centre's",
                     f"margin {f.margin_over_centre_F:+.4f}", verdict(f.margin_over_centre_F > 0)))
    else:
        rows.append(("final verified F above the verified iteration-0 box centre's", "no verified centre", "n/a"))
    rows.append((f"final optimum: predicted dx within {100 * DX_AGREEMENT:.0f} % of the verified dx",
                 f"{_percent(f.dx_rel_error)} apart (iteration {f.iteration}" +
                 (")" if f.source == "optimum" else f", acquisition {f.source}: the Gaussian process's prediction)"),
                 "n/a" if f.dx_rel_error is None else verdict(f.dx_rel_error <= DX_AGREEMENT)))
    return Table(f"Checks of run {summary.run}", ("check", "value", "result"), tuple(rows))


def _extrapolation_note(summary: RunSummary) -> str | None:
    """A warning when the final optimum's predicted dx lies far outside the dx its iteration sampled.

    "Far": beyond the sampled range by more than the range's own width. The
    model was fitted to those cycles; so far outside them its prediction is an
    extrapolation (the optimiser seeks out exactly such places).
    """
    f = summary.final
    dx = summary.iterations[f.iteration].results.sampled.dx_percent_per_cycle
    low, high = dx.min, dx.max
    width = high - low
    predicted = f.dx_pred_percent
    if f.source != "optimum" or predicted is None or low - width <= predicted <= high + width:
        return None
    return (f"the predicted dx ({predicted:.4g} %BL per cycle) lies far outside the dx sampled in iteration "
            f"{f.iteration} ([{low:.4g}, {high:.4g}] %BL): the model extrapolates there; trust the verified value")


def fine_check_table(check: FineCheck) -> Table:
    """The run's answer and the iteration-0 centre on the run's plant settings and on each fine-check level."""
    def settings(level: dict) -> str:
        return ", ".join(f"{k} = {v:g}" if isinstance(v, float) else f"{k} = {v}" for k, v in level.items())

    rows = []
    for c in (check.final, check.centre):
        if c is None:
            continue
        extrapolated = ("n/a" if c.dx_extrapolated_percent is None else
                        f"{c.dx_extrapolated_percent:.4f} (order {c.order:.2f})")
        error = "n/a" if c.discretisation_error is None else f"{100 * c.discretisation_error:+.2f} %"
        rows.append((c.label, f"{c.dx_verified_percent:.4f}", ", ".join(f"{v:.4f}" for v in c.dx_levels_percent),
                     extrapolated, error, f"{c.F_verified:.4f}", f"{c.F_levels[-1]:.4f}"))
    levels = "; ".join(f"level {n}: {settings(level)}" for n, level in enumerate(check.levels, start=1))
    reference = "the extrapolation" if len(check.levels) == 2 else "the finest level"
    return Table(f"Fine check: the answer on finer settings ({levels})",
                 ("cycle", "dx verified (%BL)", "dx on the levels (%BL)", "dx extrapolated (%BL)",
                  f"the run's dx against {reference}", "F verified", "F on the finest level"), tuple(rows))


def run_tables(summary: RunSummary) -> list[Table]:
    """Every table of a run summary, the final optimum first.

    Parameters
    ----------
    summary : RunSummary
        A run's summary (``summary.json``).

    Returns
    -------
    list of Table
        The final optimum, the checks, then per iteration: verified F and cycles, model and optimum, box and
        optimum, execution.
    """
    its, order = _iterations(summary), _param_order(summary)
    scores = []
    for k, it in its:
        m, s, o = it.results.model, it.results.sampled, it.results.optimum
        scores.append((k, str(m.train_simulations), f"{m.gamma_r_dot:.3f}", f"{m.gamma_xi:.3f}",
                       f"{100 * m.free_run_dx_rel_error:.1f} %", f"{s.dx_percent_per_cycle.mean:.4f}",
                       f"{s.best_F:.4f}", f"{o.dx_pred_percent:.4f}", f"{o.dx_verified_percent:.4f}",
                       f"{o.F_pred:.4f}", f"{o.F_verified:.4f}"))
    boxes = [(k, ", ".join(f"{n} [{lo:.4g}, {hi:.4g}]" for n, (lo, hi) in _ordered(it.results.box, order)),
              _fmt_params(it.results.optimum.params, order)) for k, it in its]
    execution = [(k, str(e.simulations), str(e.cache.hits), str(e.cache.misses), f"{e.wall_time_s:.1f}")
                 for k, e in ((k, it.execution) for k, it in its)]
    progress, spent, incumbent = [], 0, -float("inf")
    for k, it in its:
        r = it.results
        spent += it.execution.cycles
        incumbent = max(incumbent, r.best_F)
        runs = 1 + (r.centre is not None) + len(r.acquisitions)
        progress.append((k, str(runs), f"{r.optimum.F_verified:.4f}",
                         f"{max(a.F_verified for a in r.acquisitions):.4f}" if r.acquisitions else "-",
                         f"{incumbent:.4f}", str(it.execution.cycles), str(spent)))
    return [
        final_table(summary),
        checks_table(summary),
        *([] if summary.fine_check is None else [fine_check_table(summary.fine_check)]),
        Table("Verified F and cost per iteration",
              ("iteration", "verified runs", "optimum F verified", "best acquisition F verified",
               "best verified F so far", "cycles simulated", "cycles so far"), tuple(progress)),
        Table("Model and optimum per iteration",
              ("iteration", "fitted on (simulations)", "Gamma r_dot", "Gamma xi", "free-run dx error", "sampled dx mean", "best sampled F",
               "optimum dx pred", "optimum dx verified", "F pred", "F verified"), tuple(scores)),
        Table("Search box and optimum per iteration", ("iteration", "box", "optimum"), tuple(boxes)),
        Table("Execution per iteration", ("iteration", "simulations", "cache hits", "cache misses", "wall time (s)"),
              tuple(execution)),
    ]


def _title(summary: RunSummary) -> str:
    return f"gelcrawl run {summary.run} ({summary.plant}, seed {summary.seed})"


def _markdown_table(table: Table) -> list[str]:
    return [f"## {table.title}", "", "| " + " | ".join(table.header) + " |",
            "|" + "---|" * len(table.header), *("| " + " | ".join(row) + " |" for row in table.rows), ""]


def render_markdown(summary: RunSummary) -> str:
    """A Markdown page of a run summary (the tables of :func:`run_tables`)."""
    lines = [f"# {_title(summary)}", "", _intro(summary), ""]
    for table in run_tables(summary):
        lines += _markdown_table(table)
    return "\n".join(lines)


_CSS = ("body{font-family:sans-serif;margin:1.5em;color:#222}table{border-collapse:collapse;margin:0.5em 0 1.5em}"
        "th,td{border:1px solid #bbb;padding:0.25em 0.6em;text-align:left;font-size:0.9em}"
        "th{background:#eee}p{max-width:60em}")


def _html_table(table: Table) -> str:
    head = "".join(f"<th>{escape(c)}</th>" for c in table.header)
    body = "".join("<tr>" + "".join(f"<td>{escape(c)}</td>" for c in row) + "</tr>\n" for row in table.rows)
    return f"<h2>{escape(table.title)}</h2>\n<table>\n<thead><tr>{head}</tr></thead>\n<tbody>\n{body}</tbody>\n</table>\n"


def _html_page(title: str, intro: str, tables: list[Table]) -> str:
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            f"<title>{escape(title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n<h1>{escape(title)}</h1>\n"
            f"<p>{escape(intro)}</p>\n" + "".join(_html_table(t) for t in tables) + "</body>\n</html>\n")


def render_html(summary: RunSummary) -> str:
    """A standalone HTML page of a run summary (the tables of :func:`run_tables`), shown inside the report."""
    return _html_page(_title(summary), _intro(summary), run_tables(summary))


def sweep_table(summaries: list[RunSummary]) -> Table:
    """The final optimum of each run, one row per run (an acquisition's prediction is its Gaussian process's)."""
    rows = tuple((s.run, str(s.lambda_percent_per_h), f"{s.final.F_verified:.4f}", f"{s.final.dx_verified_percent:.4f}",
                  f"{s.final.dx_pred_percent:.4f}", s.final.source,
                  _fmt_params(s.final.params, _param_order(s))) for s in summaries)
    return Table("Final optimum per run", ("run", "lambda", "final F verified", "dx verified (%BL)", "dx predicted",
                                           "source", "optimum"), rows)


def render_sweep(summaries: list[RunSummary]) -> tuple[dict, str]:
    """Compare the final optimum of several runs: JSON mapping and Markdown table."""
    doc = {s.run: to_mapping(s.final) for s in summaries}
    return doc, "\n".join(["# gelcrawl sweep", "", *_markdown_table(sweep_table(summaries))])


def render_sweep_html(summaries: list[RunSummary]) -> str:
    """The sweep comparison as a standalone HTML page."""
    return _html_page("gelcrawl sweep", "The final verified optimum of every run (F and dx in %BL per cycle).",
                      [sweep_table(summaries)])


def _rst_text(text: str) -> str:
    """``text`` with reStructuredText (and Jinja) markup characters escaped."""
    out = re.sub(r"([\\`*_|])", r"\\\1", text)
    return out.replace("{", "\\{").replace("}", "\\}")


def _rst_table(table: Table) -> list[str]:
    lines = [".. list-table:: " + _rst_text(table.title), "   :header-rows: 1", ""]
    for row in (table.header, *table.rows):
        lines.append("   * - " + _rst_text(row[0]))
        lines += [f"     - {_rst_text(cell)}" for cell in row[1:]]
    return lines + [""]


def render_front_page(summaries: list[RunSummary], description: str) -> str:
    """The report's first page (reStructuredText): each run's final optimum with its margins, then ``description``.

    Parameters
    ----------
    summaries : list of RunSummary
        The run summaries (``summary.json``) of the runs in the report.
    description : str
        The workflow's description (reStructuredText), placed after the results.

    Returns
    -------
    str
        reStructuredText for Snakemake's global report description. The links ``Summary_`` and ``Plots_``
        open the report's categories.
    """
    lines = ["Results", "=======", "",
             "The final verified optimum of each run and its margins in the objective F = dx - lambda t_cycle "
             "over the iteration-0 baselines (dx in % body length per cycle). Per-iteration tables: Summary_; "
             "figures with what to look for in each: Plots_.", ""]
    for summary in summaries:
        lines += _rst_table(final_table(summary))
    lines += ["Workflow", "========", "", description.strip(), ""]
    return "\n".join(lines)

