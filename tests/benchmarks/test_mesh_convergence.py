"""benchmarks.studies.mesh_convergence: the cycles' names and the table."""

import numpy as np
import pytest

from benchmarks.studies.mesh_convergence import NOMINAL, cycle_params, table


def test_cycles_are_the_nominal_one_or_seeded_box_draws():
    low, high = np.zeros(6), np.ones(6)
    np.testing.assert_array_equal(cycle_params("nominal", low, high), NOMINAL)
    draw = cycle_params("random:3", low, high)
    assert np.all((draw >= 0) & (draw <= 1))
    np.testing.assert_array_equal(draw, cycle_params("random:3", low, high))  # seeded
    with pytest.raises(ValueError, match=r"cycle 'randm:3': expected 'nominal' or 'random:<seed>'"):
        cycle_params("randm:3", low, high)


def test_the_table_names_each_mesh_and_its_error():
    cases = {f"h{h}um_n{n}_c5": {"mesh": [h, n, 5], "dx_percent": 1.0 + 0.01 * h / 25, "cpu_s": 100 / h,
                                  "dof": 1000 * n} for h, n in ((100, 1), (50, 2), (25, 4))}
    text = table("nominal", cases)
    assert "| 100 um | 1.0400 (1) |  |  |" in text
    assert "observed order 1.00, extrapolated dx 1.0000 %" in text
    assert "| h25um_n4_c5 | 4000 | 4 | 1.0100 | +1.00 % |" in text
