from pathlib import Path

import numpy as np
import pytest

from analysis.cycle.waveforms import build_schedule
from fea.plants.swimmer import SwimmerSettings

REPO = Path(__file__).resolve().parents[1]
SWIMMER_CONFIG = (REPO / "config" / "config.yaml", REPO / "config" / "swimmer.yaml")
"""The config files of the swimmer job, ``snakemake --configfile config/swimmer.yaml``, in merge order."""


def resolve_swimmer_run(overrides: dict | None = None, run: str = "main") -> dict:
    """The resolved config of the swimmer job's run ``run``, with ``overrides`` deep-merged on top.

    The schema's defaults are the crawler's main job; this layers config/config.yaml, config/swimmer.yaml
    and then ``overrides`` (a config mapping, merged like one more ``--configfile``), and resolves the runs.
    """
    from analysis.pipeline.config import deep_merge, load_config_files, resolve_runs

    return resolve_runs(deep_merge(load_config_files(SWIMMER_CONFIG), overrides or {}))[run]


@pytest.fixture
def swimmer_run():
    """``swimmer_run(overrides=None, run="main") -> dict``: the swimmer job's resolved run (:func:`resolve_swimmer_run`)."""
    return resolve_swimmer_run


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
