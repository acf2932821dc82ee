"""``python -m fea verify``: pass flags, the exit status, and the independent references it uses."""

import json

import numpy as np
import pytest

from fea import cli, verify
from fea.fem.material import PAAM, PNIPAM, first_piola
from fea.verify import reference, table
from fea.verify.bending import bending_study, supports_kinematics
from fea.verify.transient import kinetics_richardson, oscillation


def test_exit_status_is_1_when_a_check_fails(tmp_path, capsys):
    out = tmp_path / "v.json"
    assert cli.main(["verify", "--only", "tangent_check", "--quick", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["summary"]["all_passed"] and data["tangent_check"]["passed"]
    # a zero tolerance makes the (inexact) finite-difference comparison fail
    assert cli.main(["verify", "--only", "tangent_check", "--quick", "--tolerance-scale", "0",
                     "--json", str(out)]) == 1
    data = json.loads(out.read_text())
    assert not data["summary"]["all_passed"] and data["tangent_check"]["passed"] is False
    assert "FAIL" in capsys.readouterr().out


def test_a_failing_identity_fails_the_command_too(monkeypatch, capsys):
    broken = {"mass_conservation": {"solvent_gained_mol_per_m": 1.0, "integrated_flux_mol_per_m": 1.1,
                                    "rel_error": 0.1, "error": 0.1, "tolerance": 1e-8, "kind": "identity"}}
    monkeypatch.setitem(verify.CHECKS, "mass_conservation", lambda quick: broken)
    assert cli.main(["verify", "--only", "mass_conservation"]) == 1
    text = capsys.readouterr().out
    assert "identity (not verification)" in text and "FAILED: solvent gained vs boundary flux" in text


def test_unknown_check_group_is_bad_input():
    assert cli.main(["verify", "--only", "no_such_check"]) == 2


def test_reports_and_skips_never_fail():
    rows = [{"check": "a", "kind": "report", "passed": None, "note": ""},
            {"check": "b", "kind": "skipped", "passed": None, "note": "not available"},
            {"check": "c", "kind": "verification", "passed": True, "note": ""}]
    s = table.summary(rows)
    assert s["all_passed"] and s["skipped"] == ["b (not available)"] and s["verification"]["passed"] == 1


def test_quick_suite_passes_and_labels_every_row(tmp_path, capsys):
    out = tmp_path / "v.json"
    assert cli.main(["verify", "--quick", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert {"mms", "free_swelling", "free_swelling_3d", "kinetics", "mass_conservation", "tangent_check",
            "oscillation", "bilayer", "bilayer_laminate"} <= set(data)
    for row in data["checks"]:
        assert row["kind"] in table.KIND_LABELS
        if row["kind"] in ("verification", "identity"):
            assert row["tolerance"] is not None and row["passed"] is True, row
    kinds = {r["check"]: r["kind"] for r in data["checks"]}
    assert kinds["solvent gained vs boundary flux"] == "identity"
    assert kinds["half time, 2 x thickness"] == "identity"
    assert data["summary"]["verification"]["passed"] >= 30
    assert "result" in capsys.readouterr().out.splitlines()[0]


def test_design_strains_follow_from_the_free_energy():
    # docs/design.md, section 5.1: free 3-D linear swelling strain relative to the cured state
    for T_C, strain in ((20, 0.0849), (41, 0.0463), (65, -0.0141)):
        lam = reference.equilibrium_stretch(T_C + 273.15, reference.REF_PNIPAM, "isotropic")
        assert lam - 1 == pytest.approx(strain, abs=5e-5)
    # pAAm does not swell: chi does not depend on temperature
    assert reference.equilibrium_stretch(293.15, reference.REF_PAAM, "isotropic") == pytest.approx(1.0, abs=1e-12)


def test_reference_stress_is_the_solver_stress_and_vanishes_at_free_swelling():
    rng = np.random.default_rng(1)
    F = np.eye(2) + 0.05 * rng.normal(size=(6, 2, 2))
    mu = rng.normal(scale=50.0, size=6)
    for layer, gel in ((PNIPAM, reference.REF_PNIPAM), (PAAM, reference.REF_PAAM)):
        mine = reference.first_piola_2d(F, mu, 305.0, gel)
        assert np.allclose(mine, first_piola(F, mu, 305.0, layer), rtol=1e-10, atol=1e-6)
    lam = reference.equilibrium_stretch(300.0, reference.REF_PNIPAM, "plane_strain")
    P = reference.first_piola_2d(lam * np.eye(2), 0.0, 300.0, reference.REF_PNIPAM)
    assert np.abs(P).max() < 1e-6 * reference.REF_PNIPAM.G


def _timoshenko(t1, t2, E1, E2, d):
    m, n, h = t1 / t2, E1 / E2, t1 + t2
    return 6 * d * (1 + m) ** 2 / (h * (3 * (1 + m) ** 2 + (1 + m * n) * (m**2 + 1 / (m * n))))


def test_laminate_formula_reduces_to_timoshenko_in_plane_strain():
    t1, t2, E1, E2, nu1, nu2, s = 7e-5, 1.3e-4, 3e4, 7e3, 0.3, 0.45, 2e-3
    k = reference.laminate_curvature([(t1, E1, nu1, 0.0), (t2, E2, nu2, s)], "plane_strain")
    # plane strain: moduli E / (1 - nu^2), free mismatch (1 + nu) s; top swells, so the ends bend down
    assert -k == pytest.approx(_timoshenko(t1, t2, E1 / (1 - nu1**2), E2 / (1 - nu2**2), (1 + nu2) * s), rel=1e-10)
    # with nu = 0 there is no out-of-plane coupling: both kinematics agree
    ps = reference.laminate_curvature([(t1, E1, 0.0, 0.0), (t2, E2, 0.0, s)], "plane_strain")
    gps = reference.laminate_curvature([(t1, E1, 0.0, 0.0), (t2, E2, 0.0, s)], "generalised_plane_strain")
    assert ps == pytest.approx(gps, rel=1e-12)
    # identical elastic layers: the uniform out-of-plane strain (s / 2) does not change the bending,
    # both give 3 (1 + nu) s / (2 h) (worked out by hand from the three balance equations)
    for kin in ("plane_strain", "generalised_plane_strain"):
        k = reference.laminate_curvature([(t1, E1, nu1, 0.0), (t1, E1, nu1, s)], kin)
        assert -k == pytest.approx(1.5 * (1 + nu1) * s / (2 * t1), rel=1e-10)


def test_free_swelling_matches_the_free_energy_minimum():
    for r in verify.free_swelling((20, 65)):
        assert r["error"] < 1e-10
    for r in verify.free_swelling_3d((20, 41, 65)):
        assert r["kind"] == "skipped" or r["error"] <= r["tolerance"]


def test_kinetics_against_a_richardson_reference():
    r = kinetics_richardson()
    assert r["order_time"] == pytest.approx(1.0, abs=0.3)
    assert r["order_space"] == pytest.approx(2.0, abs=0.3)
    assert all(c["error"] <= c["tolerance"] for c in r["checks"])


def test_no_oscillation_in_paam_above_the_minimum_step():
    ok, short = oscillation(first_step_factors=(0.2, 0.02), layer=PAAM, bath_mu=-0.5)
    assert ok["max_excursion_fraction"] <= 0.01
    assert short["max_excursion_fraction"] > 0.1  # the bound is real


def test_drained_bilayer_bends_as_the_laminate_formula():
    study = bending_study(small_steps_K=(0.5,), large_C=(), meshes=((16, 2),))
    for e in study["bilayer_laminate"]:
        assert e["kind"] == "skipped" or e["error"] < 2e-3, e
    assert all(e["curvature_fe_1_per_m"] < 0 for e in study["bilayer_laminate"] if e["kind"] != "skipped")
    assert supports_kinematics() or study["bilayer_laminate"][-1]["kind"] == "skipped"
