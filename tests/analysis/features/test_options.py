"""The feature options' ranges: the schema's, applied by the command lines before any record is read or simulated."""

import logging

import pytest

from analysis.features.options import FEATURE_RANGES, check_feature_options
from analysis.pipeline.cli import main as analysis_main
from analysis.pipeline.config import load_schema


def test_the_ranges_are_the_schemas():
    features = load_schema()["properties"]["features"]["properties"]
    for name, (low, high) in FEATURE_RANGES.items():
        assert (features[name]["minimum"], features[name]["maximum"]) == (low, high), name
        assert features[name]["type"] == ("integer" if isinstance(low, int) else "number"), name


@pytest.mark.parametrize("options, message", [
    ({"cutoff_harmonics": 1e-9}, "feature option cutoff_harmonics = 1e-09; expected a number in [1, 1000]"),
    ({"cutoff_harmonics": 1e300}, "feature option cutoff_harmonics = 1e+300; expected a number in [1, 1000]"),
    ({"filter_order": 4.0}, "feature option filter_order = 4.0; expected an integer in [1, 10]"),
    ({"filter_order": True}, "feature option filter_order = True; expected an integer in [1, 10]"),
    ({"phaser_order": 0}, "feature option phaser_order = 0; expected an integer in [1, 1000]"),
    ({"phase": "hilbert"}, "feature option phase = 'hilbert'; expected 'input' or 'phaser'"),
])
def test_an_option_out_of_range_is_named(options, message):
    with pytest.raises(ValueError) as err:
        check_feature_options(**options)
    assert str(err.value) == message
    check_feature_options(cutoff_harmonics=48.0, filter_order=4, phase="input", phaser_order=10)


def test_the_simulation_job_refuses_a_bad_option_before_it_simulates(tmp_path, caplog):
    args = ["simulation-job", "--schedule", str(tmp_path / "missing.json"), "--sim-id", "train00", "--plant",
            "swimmer", "--settings", "S.yaml", "--cache", str(tmp_path / "cache"), "--provenance",
            str(tmp_path / "P.json"), "--record", str(tmp_path / "R.h5"), "--features", str(tmp_path / "F.h5"),
            "--cutoff-harmonics", "1e-9"]
    with caplog.at_level(logging.ERROR, logger="analysis"):
        assert analysis_main(args) == 2
    errors = [r.getMessage() for r in caplog.records if r.levelno >= logging.ERROR]
    assert errors == ["bad input: feature option cutoff_harmonics = 1e-09; expected a number in [1, 1000]"]
    assert not (tmp_path / "cache").exists() and not (tmp_path / "R.h5").exists()
