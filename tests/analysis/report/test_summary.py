"""Rendering of run summaries: Markdown, the HTML page in the report, and the report's first page."""

import json
import re

import pytest
from docutils.core import publish_parts
from summary_example import example_summary, final_of, typed

from analysis.report.render import (
    checks_table,
    final_table,
    render_front_page,
    render_html,
    render_markdown,
    render_sweep,
    render_sweep_html,
    run_tables,
)
from analysis.report.results import ResultFormatError
from analysis.report.summary import RunSummary


def _rst_to_html(rst: str) -> str:
    """docutils' HTML of ``rst`` with the category links Snakemake's report appends; any warning fails."""
    links = "\n\n.. _Summary: javascript:app.showCategory('Summary')\n.. _Plots: javascript:app.showCategory('Plots')\n"
    return publish_parts(rst + links, writer="html", settings_overrides={"report_level": 2, "halt_level": 2})["body"]


@pytest.fixture
def doc():
    """The example summary as a mapping, to edit; ``typed(doc)`` is its RunSummary."""
    return example_summary()


@pytest.fixture
def summary(doc):
    return typed(doc)


def test_final_table_states_the_optimum_and_both_margins(summary):
    table = final_table(summary)
    cells = dict(table.rows)
    assert table.title == "Final optimum of run main"
    assert cells["cycle parameters"] == "T_low=20, T_high=65, t_cycle=5.96, eta_ramp=0.03125"
    assert cells["F verified (predicted)"] == "0.4667 (0.4697)"
    assert cells["margin in F over the best iteration-0 sampled cycle"] == "+0.1390"
    assert cells["margin in F over the verified iteration-0 box centre"] == "+0.5590"


def test_final_table_warns_when_the_prediction_lies_far_outside_the_samples(doc):
    assert not any(row[0] == "warning" for row in final_table(typed(doc)).rows)  # 0.77 within the sampled dx
    k = str(doc["final"]["iteration"])
    results = doc["iterations"][k]["results"]
    dx = results["sampled"]["dx_percent_per_cycle"]
    results["optimum"]["dx_pred_percent"] = dx["max"] + 1.01 * (dx["max"] - dx["min"])
    cells = dict(final_table(typed(doc)).rows)
    assert re.search(rf"predicted dx \([0-9.]+ %BL per cycle\) lies far outside the dx sampled in iteration {k} "
                     r"\(\[-0\.1, [0-9.]+\] %BL\): the model extrapolates", cells["warning"]), cells["warning"]
    results["optimum"]["dx_pred_percent"] = dx["max"] + 0.99 * (dx["max"] - dx["min"])
    assert "warning" not in dict(final_table(typed(doc)).rows)


def test_final_table_leaves_out_a_missing_centre(doc):
    del doc["iterations"]["0"]["results"]["centre"]
    assert "margin_over_centre_F" not in final_of(doc)
    assert not any("box centre" in row[0] for row in final_table(typed(doc)).rows)


def test_the_final_optimum_is_the_best_verified_of_any_iteration(doc):
    """An iteration whose optimum verifies below an earlier one's does not replace it as the run's answer."""
    assert doc["final"]["iteration"] == 2 and doc["final"]["last"]["iteration"] == 2
    assert not any(row[0].startswith("the last iteration") for row in final_table(typed(doc)).rows)
    its = doc["iterations"]
    its["1"]["results"]["optimum"] = {**its["1"]["results"]["optimum"], "F_verified": 0.48, "F_pred": 0.50,
                                      "dx_pred_percent": 0.80, "dx_verified_percent": 0.78, "dx_rel_error": 0.0256}
    its["2"]["results"]["optimum"] = {**its["2"]["results"]["optimum"], "dx_rel_error": 0.167}
    final = final_of(doc)
    assert final["iteration"] == 1 and final["F_verified"] == 0.48 and final["dx_rel_error"] == 0.0256
    assert final["margin_over_best_sampled_F"] == pytest.approx(0.48 - 0.3277)
    assert final["margin_over_centre_F"] == pytest.approx(0.48 + 0.0923)
    assert final["last"]["iteration"] == 2 and final["last"]["F_verified"] == 0.4667
    summary = typed(doc)
    cells = dict(final_table(summary).rows)
    assert cells["iteration"] == "1"
    assert cells["the last iteration's optimum (verified below this one)"].startswith(
        "iteration 2: F verified 0.4667 (predicted 0.4697), dx verified 0.7646 %BL (predicted 0.7681, 16.7 % apart;")
    rows = {row[0]: row[1:] for row in checks_table(summary).rows}
    assert rows["final optimum: predicted dx within 15 % of the verified dx"] == ("2.6 % apart (iteration 1)", "pass")
    its["1"]["results"]["optimum"]["F_verified"] = 0.4667  # a tie goes to the earlier iteration
    assert final_of(doc)["iteration"] == 1


def test_an_acquisition_that_verifies_best_is_the_answer(doc):
    """The run's answer is the best verified cycle, an acquisition included; it has no predicted dx."""
    acq = {"sim": "acq01", "params": {"T_low": 20.0, "T_high": 64.0, "t_cycle": 6.0, "eta_ramp": 0.03125},
           "F_mean": 0.47, "F_sd": 0.002, "F_verified": 0.4701, "dx_verified_percent": 0.77, "t_cycle_h": 6.0}
    doc["iterations"]["1"]["results"]["acquisitions"] = [dict(acq, sim="acq00", F_verified=0.40), acq]
    final = final_of(doc)
    assert (final["iteration"], final["source"], final["F_verified"], final["F_pred"]) == (1, "acq01", 0.4701, 0.47)
    # the process's prediction as a displacement: F_mean + lambda t_cycle, lambda t_cycle = 0.77 - 0.4701
    assert final["dx_pred_percent"] == pytest.approx(0.47 + 0.77 - 0.4701)
    assert final["dx_rel_error"] == pytest.approx(0.0001 / 0.77)
    assert final["margin_over_best_sampled_F"] == pytest.approx(0.4701 - 0.3277)
    summary = typed(doc)
    cells = dict(final_table(summary).rows)
    assert cells["iteration"] == "1, acquisition acq01"
    assert cells["dx verified (predicted), %BL per cycle"] == "0.7700 (0.7699, 0.0 % apart, the Gaussian process)"
    rows = {row[0]: row[1:] for row in checks_table(summary).rows}
    assert rows["final optimum: predicted dx within 15 % of the verified dx"] == (
        "0.0 % apart (iteration 1, acquisition acq01: the Gaussian process's prediction)", "pass")
    # the per-iteration table: the incumbent so far and the cycles each iteration cost
    table = next(t for t in run_tables(summary) if t.title == "Verified F and cost per iteration")
    assert table.rows == (("0", "2", "0.4100", "-", "0.4100", "140", "140"),
                          ("1", "3", "0.4500", "0.4701", "0.4701", "136", "276"),
                          ("2", "1", "0.4667", "-", "0.4701", "136", "412"))
    # a sweep of such runs states the source and no prediction
    _, text = render_sweep([summary])
    assert "| main | " in text and "| 0.4701 | 0.7700 | 0.7699 | acq01 |" in text


def test_checks_pass_and_fail_on_the_targets(doc):
    rows = {row[0]: row[1:] for row in checks_table(typed(doc)).rows}
    assert rows["iteration 0: held-out Gamma r_dot and Gamma xi >= 0.5"] == ("0.910 and 0.870", "pass")
    assert rows["final verified F above the best iteration-0 sampled cycle's"] == ("margin +0.1390", "pass")
    assert rows["final verified F above the verified iteration-0 box centre's"] == ("margin +0.5590", "pass")
    assert rows["final optimum: predicted dx within 15 % of the verified dx"] == ("0.5 % apart (iteration 2)", "pass")
    first = doc["iterations"]["0"]["results"]
    first["model"]["gamma_xi"] = 0.49
    doc["iterations"]["2"]["results"]["optimum"]["dx_rel_error"] = 0.151
    first["sampled"]["best_F"] = doc["final"]["F_verified"] + 0.01
    del first["centre"]
    rows = {row[0]: row[1:] for row in checks_table(typed(doc)).rows}
    assert rows["iteration 0: held-out Gamma r_dot and Gamma xi >= 0.5"] == ("0.910 and 0.490", "FAIL")
    assert rows["final verified F above the best iteration-0 sampled cycle's"] == ("margin -0.0100", "FAIL")
    assert rows["final verified F above the verified iteration-0 box centre's"] == ("no verified centre", "n/a")
    assert rows["final optimum: predicted dx within 15 % of the verified dx"] == ("15.1 % apart (iteration 2)", "FAIL")


def test_every_table_row_fills_its_header(summary):
    tables = run_tables(summary)
    assert tables[0].title.startswith("Final optimum")
    for table in tables:
        assert table.rows and all(len(row) == len(table.header) for row in table.rows), table.title


def test_markdown_starts_with_the_final_optimum(summary):
    text = render_markdown(summary)
    headings = re.findall(r"^## (.+)$", text, flags=re.M)
    assert headings == [t.title for t in run_tables(summary)]
    assert "| margin in F over the verified iteration-0 box centre | +0.5590 |" in text


def test_html_page_holds_every_table_as_html(summary):
    page = render_html(summary)
    assert page.startswith("<!DOCTYPE html>") and page.count("<table>") == len(run_tables(summary))
    assert "<td>margin in F over the best iteration-0 sampled cycle</td><td>+0.1390</td>" in page
    assert page.index("Final optimum") < page.index("Model and optimum per iteration")


def test_html_escapes_cell_text(doc):
    doc["run"] = "a<b>&c"
    page = render_html(typed(doc))
    assert "a&lt;b&gt;&amp;c" in page and "a<b>" not in page


def test_front_page_renders_as_an_html_table_before_the_description(summary):
    rst = render_front_page([summary], "The *workflow* description.")
    html = _rst_to_html(rst)
    final = html[:html.index("Workflow")]
    assert "<table" in final and "T_low=20, T_high=65, t_cycle=5.96, eta_ramp=0.03125" in final
    assert "+0.5590" in final and "+0.1390" in final
    assert "<em>workflow</em>" in html[html.index("Workflow"):]


def test_front_page_escapes_markup_in_names(doc):
    doc["run"] = "run_ *x* `y` {{ z }}"
    rst = render_front_page([typed(doc)], "")
    assert "{{" not in rst  # Snakemake renders the page with Jinja first
    html = _rst_to_html(rst)
    assert "run_ *x* `y` {{ z }}" in html


def test_sweep_renders_one_row_per_run(summary, doc):
    other = typed({**doc, "run": "lambda_high", "lambda_percent_per_h": 0.2})
    sweep, text = render_sweep([summary, other])
    assert set(sweep) == {"main", "lambda_high"} and sweep["main"] == doc["final"]
    assert "| lambda_high | 0.2 | 0.4667 |" in text
    assert render_sweep_html([summary, other]).count("<tr>") == 3


def test_rendering_does_not_depend_on_the_json_key_order(summary, doc):
    reread = RunSummary.from_json(json.loads(json.dumps(doc, sort_keys=True)))
    assert render_html(reread) == render_html(summary)
    assert render_front_page([reread], "") == render_front_page([summary], "")
    assert dict(final_table(summary).rows)["cycle parameters"].startswith("T_low=20, T_high=65, t_cycle")


def test_iterations_are_listed_in_numeric_order(doc):
    one = doc["iterations"]["1"]
    doc["iterations"] = {str(k): doc["iterations"]["0"] if k == 0 else one for k in range(12)}
    reread = typed(json.loads(json.dumps(doc, sort_keys=True)))
    for table in run_tables(reread)[2:]:  # after the final optimum and the checks
        assert [row[0] for row in table.rows] == [str(k) for k in range(12)], table.title


def test_the_summary_round_trips_and_checks_its_format_and_final(doc, tmp_path):
    summary = RunSummary.from_json(doc)
    assert summary.to_json() == doc and summary.final.iteration == 2
    summary.write(tmp_path / "summary.json")
    assert RunSummary.read(tmp_path / "summary.json") == summary
    with pytest.raises(ResultFormatError, match=r"summary: format None, expected 'gelcrawl-summary/2'"):
        RunSummary.from_json({k: v for k, v in doc.items() if k != "format"})
    with pytest.raises(ResultFormatError, match=r"its 'final' is not the best verified optimum"):
        RunSummary.from_json({**doc, "final": {**doc["final"], "iteration": 0}})
    del doc["iterations"]["1"]["results"]["sampled"]["best_F"]
    with pytest.raises(ResultFormatError, match=r"summary.iterations.1.results.sampled: no key 'best_F'"):
        typed(doc)


def _fine_check(iteration, source, dx, dx_levels, extrapolated=None, order=None):
    reference = dx_levels[-1] if extrapolated is None else extrapolated
    cycle = {"label": "final answer", "params": {"T_low": 20.0}, "dx_verified_percent": dx, "F_verified": dx - 0.3,
             "dx_levels_percent": dx_levels, "F_levels": [v - 0.3 for v in dx_levels], "order": order,
             "dx_extrapolated_percent": extrapolated, "discretisation_error": dx / reference - 1}
    levels = [{"substeps": 8 * 2**n} for n in range(len(dx_levels))]
    return {"format": "gelcrawl-fine-check/1", "levels": levels, "refinement_ratio": 2.0, "iteration": iteration,
            "source": source, "final": cycle}


def test_the_fine_check_is_a_table_and_must_be_of_the_answer(doc):
    final = typed(doc).final
    doc["fine_check"] = _fine_check(final.iteration, final.source, 0.80, [0.75])
    table = next(t for t in run_tables(typed(doc)) if t.title.startswith("Fine check"))
    assert table.title == "Fine check: the answer on finer settings (level 1: substeps = 8)"
    assert table.header[4] == "the run's dx against the finest level"
    assert table.rows == (("final answer", "0.8000", "0.7500", "n/a", "+6.67 %", "0.5000", "0.4500"),)
    doc["fine_check"] = _fine_check(final.iteration, final.source, 0.80, [0.76, 0.74], extrapolated=0.72, order=1.0)
    summary = typed(doc)
    table = next(t for t in run_tables(summary) if t.title.startswith("Fine check"))
    assert table.title == "Fine check: the answer on finer settings (level 1: substeps = 8; level 2: substeps = 16)"
    assert table.rows == (("final answer", "0.8000", "0.7600, 0.7400", "0.7200 (order 1.00)", "+11.11 %", "0.5000",
                           "0.4400"),)
    assert RunSummary.from_json(json.loads(json.dumps(summary.to_json()))).fine_check == summary.fine_check
    doc["fine_check"] = _fine_check(final.iteration + 7, "optimum", 0.80, [0.75])
    with pytest.raises(ValueError, match=rf"the fine check re-simulated iteration {final.iteration + 7}'s optimum, "
                                         rf"but the run's answer is iteration {final.iteration}'s {final.source}"):
        typed(doc)
