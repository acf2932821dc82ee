import h5py
import numpy as np
import pytest

from fea.core.errors import RecordError
from fea.core.record import FORMAT, read_record, write_record
from fea.plants.swimmer import simulate_swimmer


@pytest.fixture
def record(swimmer_settings, nominal_schedule):
    return simulate_swimmer(nominal_schedule, swimmer_settings).with_key("ab" * 32)


def test_round_trip_keeps_every_field(tmp_path, record):
    path = tmp_path / "R.h5"
    write_record(path, record)
    back = read_record(path)
    for name in ("time_s", "temperature_C", "shape", "pose", "cycle_start_s", "cycle_params"):
        np.testing.assert_array_equal(getattr(back, name), getattr(record, name))
    np.testing.assert_array_equal(back.schedule.time_s, record.schedule.time_s)
    assert back.shape_names == ("alpha1", "alpha2")
    assert back.param_names == ("T_low", "T_high", "t_cycle", "eta_ramp")
    assert back.settings == record.settings
    assert back.key == record.key
    with h5py.File(path) as f:
        assert f.attrs["format"] == FORMAT and f.attrs["complete"]
        for name in ("time_s", "temperature_C", "shape", "pose", "cycle_start_s", "cycle_params"):
            assert "units" in f[name].attrs, name
    assert not list(tmp_path.glob(".*.tmp")), "temporary file left behind"


def test_contours_round_trip(tmp_path, record):
    from dataclasses import replace

    contour = np.random.default_rng(0).normal(size=(len(record.time_s), 5, 2))
    path = tmp_path / "R.h5"
    write_record(path, replace(record, contours={"front": contour}))
    np.testing.assert_array_equal(read_record(path).contours["front"], contour)


def test_incomplete_and_foreign_files_are_refused(tmp_path, record):
    path = tmp_path / "R.h5"
    write_record(path, record)
    with h5py.File(path, "a") as f:
        del f.attrs["complete"]
    with pytest.raises(RecordError, match="incomplete"):
        read_record(path)
    with h5py.File(path, "a") as f:
        f.attrs["format"] = "other/9"
    with pytest.raises(RecordError, match="has format 'other/9'"):
        read_record(path)
    path.write_bytes(b"not an hdf5 file")
    with pytest.raises(RecordError, match="unreadable or corrupt"):
        read_record(path)
    with pytest.raises(RecordError, match="record not found"):
        read_record(tmp_path / "none.h5")
