import json
import subprocess
import sys

import pytest

from fea.core.record import read_record


def run_fea(*args, cwd):
    return subprocess.run([sys.executable, "-m", "fea", *map(str, args)], cwd=cwd, capture_output=True, text=True)


@pytest.fixture
def inputs(tmp_path, nominal_schedule):
    (tmp_path / "W.json").write_text(json.dumps(nominal_schedule.to_json_dict()))
    (tmp_path / "S.yaml").write_text("drag_ratio: 2.0\n")
    return tmp_path


def test_simulate_with_cache(inputs):
    args = ["simulate", "--plant", "swimmer", "--settings", "S.yaml", "--schedule", "W.json",
            "--out", "R.h5", "--cache", "cache", "--provenance", "P.json"]
    first = run_fea(*args, cwd=inputs)
    assert first.returncode == 0, first.stderr
    assert "cache miss" in first.stderr
    assert json.loads((inputs / "P.json").read_text())["cache_hit"] is False
    second = run_fea(*args, cwd=inputs)
    assert second.returncode == 0 and "cache hit" in second.stderr
    note = json.loads((inputs / "P.json").read_text())
    assert note["cache_hit"] is True
    assert read_record(inputs / "R.h5").key == note["key"]
    check = run_fea("check-cache", "--cache", "cache", cwd=inputs)
    assert check.returncode == 0 and json.loads(check.stdout)["valid"] == 1


def test_bad_settings_exit_2_and_name_the_key(inputs):
    (inputs / "S.yaml").write_text("drag_ratio: 0.1\n")
    out = run_fea("simulate", "--plant", "swimmer", "--settings", "S.yaml", "--schedule", "W.json",
                  "--out", "R.h5", "--cache", "cache", cwd=inputs)
    assert out.returncode == 2
    assert "'drag_ratio' = 0.1 is out of range" in out.stderr
    assert not (inputs / "R.h5").exists() and not list(inputs.glob("cache/*/*.h5"))


def test_non_increasing_schedule_is_rejected(inputs):
    (inputs / "W.json").write_text(json.dumps({"time_s": [0, 10, 5], "temperature_C": [1, 2, 3]}))
    out = run_fea("simulate", "--plant", "swimmer", "--settings", "S.yaml", "--schedule", "W.json",
                  "--out", "R.h5", cwd=inputs)
    assert out.returncode == 2
    assert "time_s[1] = 10.0 is followed by time_s[2] = 5.0" in out.stderr
    assert not (inputs / "R.h5").exists()
