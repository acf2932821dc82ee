import numpy as np
import pytest

from analysis.cycle.waveforms import build_schedule
from fea.plants.swimmer import SwimmerSettings


@pytest.fixture
def swimmer_settings():
    return SwimmerSettings()


@pytest.fixture
def nominal_schedule():
    """Four nominal symmetric cycles: 30/55 C, 5 h, half of each half spent ramping."""
    return build_schedule([[30.0, 55.0, 5.0, 0.5]] * 4, "symmetric", 50.0)


@pytest.fixture
def perturbed_schedule():
    rng = np.random.default_rng(7)
    params = np.column_stack([rng.uniform(20, 41, 3), rng.uniform(45, 65, 3),
                              rng.uniform(2, 8, 3), rng.uniform(1 / 32, 1, 3)])
    return build_schedule(params, "symmetric", 50.0)


@pytest.fixture
def rng():
    return np.random.default_rng(0)
