"""Transient checks of the gel solver (fast versions of ``python -m fea verify``)."""

import json
import subprocess
import sys

import numpy as np
import pytest

from fea import verify
from fea.fem.material import PNIPAM, T_CURE_K


def test_thickness_follows_the_plane_sheet_series():
    # a small step (0.25 K) keeps the linearised series valid; 1 K gives 0.02 (nonlinear D_c)
    t, frac, _ = verify.swell_layer(1e-4, PNIPAM, T_CURE_K - 0.25, steps=100)
    err = np.abs(frac - verify.crank_series(t))
    assert err.max() < 0.02, err.max()
    assert frac[-1] == pytest.approx(verify.crank_series(t[-1:])[0], abs=5e-3)


def test_half_time_scales_with_thickness_squared_and_inverse_diffusivity():
    result = verify.kinetics(steps=40, ny=4)
    assert result["half_time_ratio_double_thickness"] == pytest.approx(4.0, rel=0.05)
    assert result["half_time_ratio_tenfold_diffusivity"] == pytest.approx(10.0, rel=0.05)


def test_solvent_gained_equals_the_integrated_boundary_flux():
    result = verify.mass_conservation()
    assert result["solvent_gained_mol_per_m"] > 0
    assert result["rel_error"] < 1e-8


def test_no_spurious_oscillation_above_the_minimum_step():
    """mu stays within [undrained, bath] to 1 % of the jump when the first step is >= 0.2 h^2 / D_c.

    Much shorter first steps leave the diffusion layer thinner than one element and mu
    undershoots (22 % at 0.02 h^2 / D_c); the adaptive stepper must respect the bound.
    """
    for ny in (8, 16):
        ok, short = verify.oscillation(ny=ny, first_step_factors=(0.25, 0.02))
        assert ok["max_excursion_fraction"] <= 0.01
        assert short["max_excursion_fraction"] > 0.1  # the bound is real, not slack


def test_verify_command_writes_every_entry(tmp_path):
    # --quick: the full report (`python -m fea verify`, several minutes) is the verification command, not CI's
    out = subprocess.run([sys.executable, "-m", "fea", "verify", "--quick", "--json", str(tmp_path / "v.json")],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    data = json.loads((tmp_path / "v.json").read_text())
    assert {"free_swelling", "kinetics", "mass_conservation", "tangent_check", "oscillation", "bilayer"} <= set(data)
    assert all(r["rel_error"] < 1e-6 for r in data["free_swelling"])
    assert data["tangent_check"]["max_rel_error"] < 1e-6
    assert "free swelling J at 20 C" in out.stdout
    small = [b for b in data["bilayer"] if b["small_mismatch"]]
    assert small and all(b["rel_error"] < 0.05 and b["curvature_fe_1_per_m"] < 0 for b in small)
