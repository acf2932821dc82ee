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


def _rewrite(path, name, data):
    """Replace dataset ``name`` by ``data`` (keeping its attributes) and re-seal the file with a matching checksum."""
    from fea.core.record import record_checksum

    with h5py.File(path, "r+") as f:
        attrs = dict(f[name].attrs) if name in f else {"units": "m"}
        if name in f:
            del f[name]
        f.create_dataset(name, data=data)
        f[name].attrs.update(attrs)
        f.attrs["checksum"] = record_checksum(f)


def test_datasets_are_contiguous_and_sealed_by_a_checksum(tmp_path, record):
    path = tmp_path / "R.h5"
    write_record(path, record)
    with h5py.File(path) as f:
        assert len(f.attrs["checksum"]) == 64
        for name in ("time_s", "shape", "pose", "schedule/time_s"):
            assert f[name].chunks is None and f[name].compression is None and f[name].id.get_offset() > 0, name
    assert (path.stat().st_mode & 0o777) != 0o444
    write_record(tmp_path / "ro.h5", record, read_only=True)
    assert (tmp_path / "ro.h5").stat().st_mode & 0o222 == 0  # no write bit for anyone


@pytest.mark.parametrize("edit, value", [
    ("pose", lambda v: v + np.eye(*v.shape) * 1e-12),    # one value, one ulp-sized change
    ("schedule/temperature_C", lambda v: v[::-1]),
    ("attr:settings", '{"drag_ratio": 3.0}'),
    ("attr:body_length_m", 2.0),
    ("units:time_s", "h"),
])
def test_an_in_place_edit_fails_the_checksum(tmp_path, record, edit, value):
    path = tmp_path / "R.h5"
    write_record(path, record)
    with h5py.File(path, "r+") as f:
        if edit.startswith("attr:"):
            f.attrs[edit[5:]] = value
        elif edit.startswith("units:"):
            f[edit[6:]].attrs["units"] = value
        else:
            f[edit][...] = value(f[edit][()])
    with pytest.raises(RecordError, match=r"fails its checksum \(stored [0-9a-f]{64}, computed [0-9a-f]{64}\)"):
        read_record(path)


def test_pose_rows_that_do_not_match_time_rows_are_refused_naming_both_shapes(tmp_path, record):
    from dataclasses import replace

    n = len(record.time_s)
    expected = rf"dataset 'pose' has shape \({n - 1}, 3\), expected \({n}, 3\) .*'time_s' has shape \({n},\)"
    with pytest.raises(RecordError, match=expected):
        write_record(tmp_path / "bad.h5", replace(record, pose=record.pose[:-1]))
    assert not (tmp_path / "bad.h5").exists()
    path = tmp_path / "R.h5"
    write_record(path, record)
    _rewrite(path, "pose", record.pose[:-1])  # a consistent checksum: only the shapes can tell
    with pytest.raises(RecordError, match=expected):
        read_record(path)


@pytest.mark.parametrize("name, data, expected", [
    ("cycle_params", lambda r: r.cycle_params[:-1], r"'cycle_params' has shape \(3, 4\), expected \(4, 4\)"),
    ("schedule/temperature_C", lambda r: r.schedule.temperature_C[:-1],
     r"'schedule/temperature_C' has shape \(16,\), expected \(17,\)"),
    ("shape", lambda r: r.shape[:, :1], r"'shape' has shape \(601, 1\), expected \(601, 2\)"),
    ("temperature_C", lambda r: r.temperature_C[:, None], r"'temperature_C' has shape \(601, 1\), expected \(601,\)"),
    ("contours/front", lambda r: np.zeros((len(r.time_s), 4, 3)), r"'contours/front' has shape \(601, 4, 3\)"),
])
def test_shapes_that_do_not_fit_together_are_refused(tmp_path, record, name, data, expected):
    path = tmp_path / "R.h5"
    write_record(path, record)
    _rewrite(path, name, data(record))
    with pytest.raises(RecordError, match=expected):
        read_record(path)
