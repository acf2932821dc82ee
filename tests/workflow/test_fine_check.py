"""The fine check: the run's answer and the iteration-0 centre simulated again on finer plant settings, beside
the run's own verification in summary.json and summary.md."""

import json
import subprocess
import sys

import pytest
import yaml

from analysis.report.summary import RunSummary
from fea.core.record import read_record

pytestmark = [pytest.mark.workflow, pytest.mark.xdist_group("tiny_run")]  # the session's tiny run

# the swimmer's RK4 pose steps per output: 4 (the run's), then 8 and 16
SETTINGS = {"fine_check": {"levels": [{"substeps": 8}, {"substeps": 16}]}}


@pytest.fixture(scope="module")
def checked(copy_tiny_run, tmp_path_factory):
    workdir = copy_tiny_run(tmp_path_factory.mktemp("fine") / "run")
    (workdir / "fine.yaml").write_text(yaml.safe_dump(SETTINGS))
    model = workdir / "results/main/iter0/model.h5"
    before = model.stat().st_mtime_ns
    out = subprocess.run([sys.executable, "-m", "snakemake", "--workflow-profile", "workflow/profiles/default",
                          "--configfile", "config/test.yaml", "fine.yaml"], cwd=workdir, capture_output=True,
                         text=True)
    assert out.returncode == 0, out.stderr[-3000:]
    return workdir, model.stat().st_mtime_ns == before


def test_the_answer_is_simulated_again_on_the_finer_settings(checked):
    workdir, iterations_untouched = checked
    root = workdir / "results/main"
    summary = RunSummary.read(root / "summary.json")
    final, check = summary.final, summary.fine_check
    assert check is not None and check.levels == [{"substeps": 8}, {"substeps": 16}]
    assert (check.iteration, check.source) == (final.iteration, final.source)
    assert check.final.dx_verified_percent == final.dx_verified_percent  # the run's own measurement, copied
    assert check.final.params == final.params
    for level, substeps in ((1, 8), (2, 16)):
        for which in ("final", "centre"):
            assert read_record(root / f"fine_check/records/{which}_L{level}.h5").settings["substeps"] == substeps
    # RK4 on 4, 8 or 16 steps per output: the same displacement to well below the verification's ripple, but
    # not the same simulation
    for c in (check.final, check.centre):
        reference = c.dx_levels_percent[-1] if c.dx_extrapolated_percent is None else c.dx_extrapolated_percent
        assert c.discretisation_error == pytest.approx(c.dx_verified_percent / reference - 1, rel=1e-12)
        assert 0 < abs(c.discretisation_error) < 1e-4, c
        assert len(c.dx_levels_percent) == 2 and c.dx_levels_percent[0] != c.dx_levels_percent[1]
    assert iterations_untouched  # only the fine check and what reads it ran again, not the iterations


def test_the_summary_page_shows_both_displacements(checked):
    workdir, _ = checked
    page = (workdir / "results/main/summary.md").read_text()
    assert "## Fine check: the answer on finer settings (level 1: substeps = 8; level 2: substeps = 16)" in page
    check = json.loads((workdir / "results/main/fine_check/fine_check.json").read_text())
    assert check["format"] == "gelcrawl-fine-check/1"
    row = next(line for line in page.splitlines() if line.startswith("| final answer |"))
    assert f"| {check['final']['dx_levels_percent'][0]:.4f}, {check['final']['dx_levels_percent'][1]:.4f} |" in row
