"""The Snakemake HTML report of the tiny run: it opens on the final optimum, and its summary is an HTML page.

The structural checks read the report file; the browser check renders it in headless chromium with
``python -m analysis.report.browser`` and skips when chromium is not installed.
"""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from analysis.report import browser as check_report
from analysis.report.render import final_table, run_tables
from analysis.report.summary import RunSummary

REPO = Path(__file__).resolve().parents[2]
SNAKEMAKE = [sys.executable, "-m", "snakemake", "--workflow-profile", "workflow/profiles/default",
             "--configfile", "config/test.yaml"]
pytestmark = [pytest.mark.workflow, pytest.mark.xdist_group("tiny_run")]  # the session's tiny run




@pytest.fixture(scope="module")
def reported(copy_tiny_run, tmp_path_factory):
    """The tiny run (tests/workflow/conftest.py) and its single-file report, made once for this module."""
    workdir = copy_tiny_run(tmp_path_factory.mktemp("report") / "run")
    out = subprocess.run(SNAKEMAKE + ["--report", "report.html"], cwd=workdir, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr[-3000:]
    summary = RunSummary.read(workdir / "results/main/summary.json")
    return workdir, summary, (workdir / "report.html").read_text()


def _workflow_description(report_html: str) -> str:
    match = re.search(r"var workflow_desc = (\".*?\");\n", report_html, flags=re.S)
    assert match, "no workflow_desc in the report"
    return json.loads(match.group(1))


def test_first_page_holds_the_final_optimum_table(reported):
    _, summary, report_html = reported
    desc = _workflow_description(report_html)
    check_report.assert_table_rendered(final_table(summary), desc, "workflow description")
    assert desc.index("Final optimum of run main") < desc.index("Workflow")
    assert "margin in F over the verified iteration-0 box centre" in desc


def test_summary_entry_is_an_html_page_and_figures_have_captions(reported):
    _, summary, report_html = reported
    key, entry = check_report.summary_entry(report_html, "main")
    assert entry["mime_type"] == "text/html"
    entries = check_report.results_entries(report_html)
    assert not [k for k in entries if k.endswith(".md")], "markdown entries download instead of rendering"
    plots = sorted(Path(k).name for k in entries if k.endswith(".png"))
    assert plots == sorted(f"{name}.png" for name in ("cycles", "tube", "phase_error", "displacement",
                                                      "box_and_optimum"))
    for k in entries:
        assert "Look for" in entries[k]["caption"], k


def test_report_renders_in_headless_chromium(reported):
    chromium = check_report.find_chromium()
    if chromium is None and os.environ.get("GELCRAWL_REQUIRE_CHROMIUM"):
        pytest.fail("chromium is not installed but GELCRAWL_REQUIRE_CHROMIUM is set (.ci/run installs it)")
    if chromium is None:
        pytest.skip("chromium is not installed (apt-get install -y chromium); the report is checked "
                    "structurally by the other tests of this module")
    workdir, _, _ = reported
    out = subprocess.run([sys.executable, "-m", "analysis.report.browser", "--report", "report.html",
                          "--summary", "results/main/summary.json", "--screenshot", "shot.png"],
                         cwd=workdir, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "first page: final optimum table rendered" in out.stdout
    summary = RunSummary.read(workdir / "results/main/summary.json")
    assert f"all {len(run_tables(summary))} tables rendered" in out.stdout
    for name in ("shot.png", "shot_summary.png", "shot_summary_in_report.png"):
        assert (workdir / name).stat().st_size > 10_000, name
