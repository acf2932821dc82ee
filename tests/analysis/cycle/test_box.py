import numpy as np
import pytest

from analysis.cycle.box import Box, sample_cycles
from analysis.cycle.waveforms import DEFAULT_FULL_RANGES, WaveformError


@pytest.fixture
def full():
    return Box.from_mapping(DEFAULT_FULL_RANGES, "symmetric")


def test_sampling_is_reproducible_and_inside(full):
    a = sample_cycles(full, 200, np.random.default_rng(11))
    b = sample_cycles(full, 200, np.random.default_rng(11))
    c = sample_cycles(full, 200, np.random.default_rng(12))
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    assert full.contains(a).all()
    # uniform: the sample mean sits near the centre (4 sigma of a uniform mean over 200 draws)
    assert np.all(np.abs(a.mean(0) - full.centre) < 4 * full.width / np.sqrt(12 * 200))


@pytest.mark.parametrize(
    "ranges, message",
    [
        ({"T_low": [35, 30]}, "box for T_low has low 35.0 above high 30.0"),
        ({"eta_ramp": [0.01, 0.5]}, r"ramp fraction eta_ramp is \[0.01, 0.5\]; expected inside \[1/32, 1\]"),
        ({"eta_ramp": [0.5, 1.2]}, r"ramp fraction eta_ramp is \[0.5, 1.2\]"),
        ({"t_cycle": [0, 3]}, "duration t_cycle starts at 0.0 h"),
    ],
)
def test_invalid_boxes(ranges, message):
    with pytest.raises(WaveformError, match=message):
        Box.from_mapping({**DEFAULT_FULL_RANGES, **ranges}, "symmetric")


def test_box_outside_full_range(full):
    inner = Box.from_mapping({**DEFAULT_FULL_RANGES, "T_high": [40.0, 60.0]}, "symmetric")
    with pytest.raises(WaveformError, match=r"box for T_high is \[40.0, 60.0\], outside the full range \[45.0, 65.0\]"):
        inner.check_inside(full)
    Box.from_mapping({**DEFAULT_FULL_RANGES, "T_high": [50.0, 60.0]}, "symmetric").check_inside(full)


def test_json_round_trip(tmp_path, full):
    full.to_json(tmp_path / "box.json")
    back = Box.from_json(tmp_path / "box.json")
    assert back.names == full.names
    np.testing.assert_array_equal(back.low, full.low)
    np.testing.assert_array_equal(back.high, full.high)
