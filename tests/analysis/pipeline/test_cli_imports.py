"""The simulation jobs' CLI commands import only what they need (fast cached reruns).

Every simulation job starts ``python -m analysis schedule`` and ``python -m
analysis features``; importing scipy.signal (about 1 s) or the config checker
(jsonschema and the plant registry) there cost most of a cached rerun.
"""

import subprocess
import sys

import pytest

from analysis.cycle.waveforms import build_schedule
from fea.core.record import write_record
from fea.plants.swimmer import SwimmerSettings, simulate_swimmer

PROBE = """
import sys
from analysis.pipeline.cli import main
code = main(sys.argv[1:])
heavy = sorted(m for m in sys.modules if m.split(".")[0] in {"scipy", "jsonschema", "sklearn", "matplotlib"}
               or m in {"analysis.pipeline.config", "fea.plants.registry"})
print("HEAVY", " ".join(m for m in heavy if m.count(".") < 2 or m.startswith(("analysis.", "fea."))))
sys.exit(code)
"""


def _imports(args):
    out = subprocess.run([sys.executable, "-c", PROBE, *args], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    line = [x for x in out.stdout.splitlines() if x.startswith("HEAVY")][0]
    return set(line.split()[1:])


def test_schedule_imports_no_scipy_and_no_config_checker(tmp_path):
    assert _imports(["schedule", "--cycle", "30.5", "55", "5", "0.515625", "--cycles", "2",
                     "--out", str(tmp_path / "W.json")]) == set()


def test_features_import_no_scipy(tmp_path):
    schedule = build_schedule([[30.5, 55.0, 5.0, 0.515625]] * 4, "symmetric", 50.0)
    record = tmp_path / "R.h5"
    write_record(record, simulate_swimmer(schedule, SwimmerSettings()))
    heavy = _imports(["features", "--record", str(record), "--out", str(tmp_path / "F.h5"), "--warmup-cycles", "1"])
    assert not any(m.startswith(("scipy", "jsonschema", "sklearn", "matplotlib")) for m in heavy), heavy
    assert "analysis.pipeline.config" not in heavy


def test_check_config_still_loads_the_checker(tmp_path):
    pytest.importorskip("jsonschema")
    config = tmp_path / "c.yaml"
    config.write_text("seed: 3\n")
    assert "analysis.pipeline.config" in _imports(["check-config", str(config)])
