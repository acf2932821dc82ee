"""benchmarks.studies.bilayer_convergence: the time of the first sign change, against a closed form."""

import numpy as np

from benchmarks.studies.bilayer_convergence import first_sign_change_min


def test_the_first_sign_change_is_interpolated_between_outputs():
    t = np.arange(0.0, 3600.0, 120.0)
    k = 5.0 - t / 100.0  # crosses zero at t = 500 s exactly
    assert first_sign_change_min(t, k) == 500.0 / 60.0
    assert first_sign_change_min(t, np.abs(k) + 1.0) is None
    # down through zero at 1250 s (between outputs), back up at 1750 s: the first one
    assert abs(first_sign_change_min(t, np.abs(t - 1500.0) - 250.0) - 1250.0 / 60.0) < 1e-12
