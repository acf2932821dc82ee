"""Bad configs stop snakemake before any job, on one line naming the key (issue 14)."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.workflow


@pytest.mark.parametrize(
    "text, message",
    [
        ("optimisation:\n  lambda_percent_per_h: .nan\n",
         "config error: config key 'optimisation.lambda_percent_per_h' = nan is not finite"),
        ("swimmer:\n  output_dt_s: 7200\n", "model.limit_cycle_order = 10 needs at least 2 * 10 + 1 = 21 samples"),
        ("features:\n  cutoff_harmonics: 1.0e6\n", "'1.0e6' is a string in YAML 1.1; write 1.0e+6"),
    ],
)
def test_snakemake_stops_on_one_line(tmp_path, text, message):
    for name in ("Snakefile", "workflow", "config"):
        src = REPO / name
        (shutil.copytree if src.is_dir() else shutil.copy)(src, tmp_path / name)
    (tmp_path / "bad.yaml").write_text(text)
    out = subprocess.run([sys.executable, "-m", "snakemake", "-n", "--configfile", "config/test.yaml", "bad.yaml"],
                         cwd=tmp_path, capture_output=True, text=True)
    assert out.returncode != 0
    lines = [line for line in out.stderr.splitlines() if "config error:" in line]
    assert len(lines) == 1 and message in lines[0], out.stderr
    assert "Traceback" not in out.stderr and 'File "' not in out.stderr
    assert not (tmp_path / "results").exists()
