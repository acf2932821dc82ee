import numpy as np
import pytest

from analysis.features.extract import cycle_displacements, extract_features, read_features, write_features
from fea.plants.swimmer import local_connection, simulate_swimmer


def test_cycle_displacement_of_a_known_arc():
    # Constant body twist (v, 0, w) for one "cycle" of length T: exact increment is exp(T xi).
    v, w, T = 1.0, 0.3, 2.0
    t = np.linspace(0, T, 401)
    theta = w * t
    pose = np.column_stack([v / w * np.sin(theta), v / w * (1 - np.cos(theta)), theta]) + [0.5, 0.2, 0.0]
    d = cycle_displacements(t, pose, np.array([0.0]), np.array([T]))
    np.testing.assert_allclose(d[0], [v / w * np.sin(w * T), v / w * (1 - np.cos(w * T)), w * T], atol=1e-12)


def test_swimmer_features_recover_the_connection(swimmer_settings, perturbed_schedule, tmp_path):
    rec = simulate_swimmer(perturbed_schedule, swimmer_settings).with_key("k" * 64)
    f = extract_features(rec, sim_id="train00", warmup_cycles=1)
    inner = slice(5, -5)
    xi_true = -(local_connection(f.r) @ f.r_dot[:, :, None])[..., 0]
    scale = np.abs(xi_true[inner]).max(0)
    err = np.abs(f.xi[inner] - xi_true[inner]).max(0) / scale
    assert np.all(err < 0.02), err  # central differences on a 2-minute grid
    assert f.dx_percent.shape == (3,)
    assert np.all((f.phase >= 0) & (f.phase < 2 * np.pi))
    write_features(tmp_path / "F.h5", f)
    back = read_features(tmp_path / "F.h5")
    np.testing.assert_array_equal(back.xi, f.xi)
    assert back.sim_id == "train00" and back.warmup_cycles == 1 and back.shape_names == f.shape_names


def test_warmup_must_leave_cycles(swimmer_settings, nominal_schedule):
    rec = simulate_swimmer(nominal_schedule, swimmer_settings)
    with pytest.raises(ValueError, match=r"warmup_cycles = 4 must be in \[0, 4\)"):
        extract_features(rec, warmup_cycles=4)
