"""File and path problems of ``python -m fea simulate`` and ``python -m analysis``: exit 2, one line naming the path."""

import json
import logging
import subprocess
import sys

import pytest

from analysis.pipeline.cli import main as analysis_main
from fea.cli import main as fea_main


@pytest.fixture
def inputs(tmp_path, nominal_schedule, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "W.json").write_text(json.dumps(nominal_schedule.to_json_dict()))
    (tmp_path / "S.yaml").write_text("drag_ratio: 2.0\n")
    (tmp_path / "afile").write_text("not a folder\n")
    (tmp_path / "adir").mkdir()
    (tmp_path / "binary.json").write_bytes(b"\x7fELF\x02\x01\x01\x00\xff")
    return tmp_path


def _errors(caplog, logger):
    return [r.getMessage() for r in caplog.records if r.name == logger and r.levelno >= logging.ERROR]


SIMULATE = ["simulate", "--plant", "swimmer", "--settings", "S.yaml", "--schedule", "W.json"]


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--out", "afile/R.h5"], "--out afile/R.h5: afile is a file, not a folder"),
        (["--out", "adir"], "--out adir is a folder; expected a file path"),
        (["--out", "/proc/R.h5"], "--out /proc/R.h5: cannot write in folder /proc"),
        (["--out", "R.h5", "--cache", "afile"], "--cache afile: afile is a file, not a folder"),
        (["--out", "R.h5", "--cache", "afile/cache"], "--cache afile/cache: afile is a file, not a folder"),
        (["--out", "R.h5", "--provenance", "afile/P.json"], "--provenance afile/P.json: afile is a file"),
        (["--out", "R.h5", "--provenance", "adir"], "--provenance adir is a folder"),
        (["--out", "R.h5", "--provenance", "/proc/P.json"], "--provenance /proc/P.json: cannot write in folder /proc"),
    ],
)
def test_simulate_output_path_problems_exit_2_before_simulating(inputs, extra, message, caplog):
    with caplog.at_level(logging.INFO, logger="fea"):
        assert fea_main(SIMULATE + extra) == 2
    errors = _errors(caplog, "fea")
    assert len(errors) == 1 and message in errors[0] and "\n" not in errors[0]
    assert not any("simulated" in r.getMessage() or "cache miss" in r.getMessage() for r in caplog.records)
    assert not (inputs / "R.h5").exists()


@pytest.mark.parametrize(
    "schedule, settings, message",
    [
        ("missing.json", "S.yaml", "schedule file not found: missing.json"),
        ("adir", "S.yaml", "schedule file adir is a folder"),
        ("binary.json", "S.yaml", "schedule file binary.json is binary"),
        ("W.json", "missing.yaml", "settings file not found: missing.yaml"),
        ("W.json", "adir", "settings file adir is a folder"),
        ("W.json", "binary.json", "settings file binary.json is binary"),
    ],
)
def test_simulate_input_file_problems_exit_2(inputs, schedule, settings, message, caplog):
    args = ["simulate", "--plant", "swimmer", "--settings", settings, "--schedule", schedule, "--out", "R.h5"]
    with caplog.at_level(logging.ERROR, logger="fea"):
        assert fea_main(args) == 2
    errors = _errors(caplog, "fea")
    assert len(errors) == 1 and message in errors[0]


@pytest.mark.parametrize(
    "schedule, settings, message",
    [
        ({"time_s": [0, 3600, 7200], "temperature_C": [30, "40", 50]},
         "", "schedule field 'temperature_C[1]' = '40' is a string; expected a number"),
        ({"time_s": [0, "3600"], "temperature_C": [30, 40]}, "", "schedule field 'time_s[1]' = '3600' is a string"),
        ({"time_s": [0, 1e11], "temperature_C": [30, 40]}, "",
         "schedule 'time_s' spans 1e+11 s (from 0.0 to 100000000000.0); the allowed duration is (0, 1e+07] s"),
        ({"time_s": [0, 3.6e5], "temperature_C": [30, 40]}, "output_dt_s: 0.001\n",
         "swimmer setting 'output_dt_s' = 0.001 s over a schedule of 360000 s gives about 3.6e+08 output points; "
         "at most 200000 are allowed"),
        ({"time_s": [0, 3.6e5], "temperature_C": [30, 40]}, "output_dt_s: 2\nsubsteps: 64\n",
         "swimmer settings 'output_dt_s' = 2.0 s and 'substeps' = 64 give"),
    ],
)
def test_schedule_problems_exit_2_with_a_named_error(inputs, schedule, settings, message, caplog):
    (inputs / "W.json").write_text(json.dumps(schedule))
    (inputs / "S.yaml").write_text(settings)
    with caplog.at_level(logging.ERROR, logger="fea"):
        assert fea_main(SIMULATE + ["--out", "R.h5"]) == 2
    errors = _errors(caplog, "fea")
    assert len(errors) == 1 and message in errors[0], errors


def test_check_cache_on_a_file_exits_2(inputs, caplog):
    with caplog.at_level(logging.ERROR, logger="fea"):
        assert fea_main(["check-cache", "--cache", "afile"]) == 2
    assert "--cache afile is a file, not a cache folder" in _errors(caplog, "fea")[0]


@pytest.mark.parametrize(
    "args, message",
    [
        (["schedule", "--cycle", "30", "55", "5", "0.5", "--out", "afile/W.json"], "--out afile/W.json: afile is a file"),
        (["schedule", "--cycle", "30", "55", "5", "0.5", "--out", "adir"], "--out adir is a folder"),
        (["schedule", "--cycle", "30", "55", "5", "0.5", "--out", "/proc/W.json"], "cannot write in folder /proc"),
        (["schedule", "--cycle", "30", "55", "5", "0.5", "--cycles", "100000000", "--out", "W2.json"],
         "--cycles = 100000000: 5 h cycles allow a value in [1, 555]"),
        (["schedule", "--samples", "missing.json", "--sim", "train00", "--out", "W2.json"],
         "--samples missing.json: file not found"),
        (["features", "--record", "adir", "--out", "F.json"], "--record adir is a folder"),
        (["features", "--record", "R.h5", "--out", "afile/F.json"], "--out afile/F.json: afile is a file"),
    ],
)
def test_analysis_path_problems_exit_2(inputs, args, message, caplog):
    with caplog.at_level(logging.ERROR, logger="analysis"):
        assert analysis_main(args) == 2
    errors = _errors(caplog, "analysis")
    assert len(errors) == 1 and message in errors[0], errors


def test_real_process_prints_one_line_and_no_traceback(inputs):
    out = subprocess.run([sys.executable, "-m", "fea", *SIMULATE, "--out", "afile/R.h5"], cwd=inputs,
                         capture_output=True, text=True)
    assert out.returncode == 2
    assert out.stderr.count("\n") == 1 and "Traceback" not in out.stderr
    assert "--out afile/R.h5: afile is a file, not a folder" in out.stderr


def test_verify_json_path_is_checked_before_running(inputs, caplog):
    with caplog.at_level(logging.ERROR, logger="fea"):
        assert fea_main(["verify", "--only", "mms", "--json", "afile/V.json"]) == 2
    assert "--json afile/V.json: afile is a file, not a folder" in _errors(caplog, "fea")[0]
