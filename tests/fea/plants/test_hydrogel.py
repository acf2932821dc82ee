import json
import subprocess
import sys

import numpy as np
import pytest

import fea.fem.stepping
from fea.cache import SimulationCache, simulate_cached
from fea.core.errors import ConvergenceError, SettingsError
from fea.fem.material import PNIPAM, free_swelling_J
from fea.plants.hydrogel import HydrogelSettings, fit_curvature, simulate_hydrogel
from fea.core.record import read_record
from fea.core.schedule import Schedule

HOLD = Schedule([0.0, 1800.0, 6 * 3600.0], [50.0, 30.0, 30.0])  # cool to 30 C in 30 min, then hold


def test_free_block_reaches_free_swelling_on_a_hold():
    settings = HydrogelSettings(problem="free_block", length_m=2e-4, active_thickness_m=1e-4, nx=2, ny_active=1,
                                output_dt_s=1800.0, max_dt_s=900.0, kinematics="plane_strain")
    rec = simulate_hydrogel(HOLD, settings)
    area0 = 2e-4 * 1e-4
    ratio = rec.shape[:, 0] / area0
    assert rec.shape_names == ("area_m2",)
    # the body starts in equilibrium with the bath at the schedule's first temperature, not as cured
    assert ratio[0] == pytest.approx(free_swelling_J(323.15, PNIPAM), rel=1e-9)
    assert ratio[0] < 1.0  # 50 C is above T_cure = 323 K: slightly shrunk
    assert np.all(np.diff(ratio) >= -1e-10)  # swelling on cooling, monotone (to round-off)
    assert ratio[-1] == pytest.approx(free_swelling_J(303.15, PNIPAM), rel=1e-4)
    assert rec.contours["body"].shape == (len(rec.time_s), 4 * 2 + 2 * 2, 2)
    assert {"steps", "newton_iterations", "factorisations", "rejected_error", "rejected_newton", "wall_time_s",
            "dof"} <= set(rec.solver_stats)


def test_hydrogel_runs_through_the_cli_and_the_cache(tmp_path):
    (tmp_path / "W.json").write_text(json.dumps(Schedule([0.0, 600.0, 1200.0], [50.0, 45.0, 45.0]).to_json_dict()))
    (tmp_path / "S.yaml").write_text("problem: substrate_layer\nnx: 1\nny_active: 2\nlength_m: 5.0e-5\n"
                                     "active_thickness_m: 5.0e-5\noutput_dt_s: 300\n")
    cmd = [sys.executable, "-m", "fea", "simulate", "--plant", "hydrogel", "--settings", "S.yaml",
           "--schedule", "W.json", "--out", "R.h5", "--cache", "cache"]
    out = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    rec = read_record(tmp_path / "R.h5")
    assert rec.plant == "hydrogel" and len(rec.time_s) == 5
    assert rec.shape[-1, 0] > rec.shape[0, 0]  # cooling to 45 C swells the layer
    again = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True)
    assert "cache hit" in again.stderr


def test_the_first_step_after_a_kink_starts_newton_from_the_last_steps_rate(monkeypatch):
    solve = fea.fem.stepping.solve_step
    calls = []  # (guess, start state, step) of every solve, with its result

    def recording(disc, guess, U_prev, T_K, dt_s, fixed, body_force=None, **kwargs):
        res = solve(disc, guess, U_prev, T_K, dt_s, fixed, body_force, **kwargs)
        calls.append((guess.copy(), U_prev.copy(), dt_s, res.U.copy()))
        return res

    monkeypatch.setattr(fea.fem.stepping, "solve_step", recording)
    settings = HydrogelSettings(problem="free_block", nx=1, ny_active=1, output_dt_s=300.0, max_dt_s=120.0)
    simulate_hydrogel(Schedule([0.0, 600.0, 1200.0], [50.0, 45.0, 45.0]), settings)
    accepted, t = [], 0.0  # (start state, step, start time) of the accepted steps, from the chain of states
    for (_, U0, dt, _), (_, U1, _, _) in zip(calls, calls[1:] + [(None, None, None, None)]):
        if U1 is None or not np.array_equal(U0, U1):
            accepted.append((U0, dt, t))
            t += dt
    k = next(i for i, (_, _, start) in enumerate(accepted) if abs(start - 600.0) < 1e-6)  # the step after the kink
    (U_before, dt_last, _), (U, dt, _) = accepted[k - 1], accepted[k]
    first = next(c for c in calls if np.array_equal(c[1], U) and c[2] == dt)
    np.testing.assert_allclose(first[0], U + (dt / dt_last) * (U - U_before), rtol=0, atol=1e-15)
    assert np.abs(first[0] - U).max() > 0 and dt <= 0.25 * dt_last * (1 + 1e-12)


def test_at_the_minimum_step_a_failed_newton_start_is_retried_from_the_last_state(monkeypatch):
    solve = fea.fem.stepping.solve_step
    starts = {"predicted": 0, "last state": 0}

    def predictor_fails(disc, guess, U_prev, T_K, dt_s, fixed, body_force=None, **kwargs):
        if np.array_equal(guess, U_prev):
            starts["last state"] += 1
            return solve(disc, guess, U_prev, T_K, dt_s, fixed, body_force, **kwargs)
        starts["predicted"] += 1  # a predictor that leads Newton astray, at every step length
        raise ConvergenceError(f"residual history [1.0, 2.0] at dt = {dt_s:g} s")

    monkeypatch.setattr(fea.fem.stepping, "solve_step", predictor_fails)
    settings = HydrogelSettings(problem="free_block", nx=1, ny_active=1, output_dt_s=0.005)
    rec = simulate_hydrogel(Schedule([0.0, 0.01, 0.02], [50.0, 49.9, 49.9]), settings)
    assert rec.time_s[-1] == pytest.approx(0.02)
    # the steps with a predictor fall to the minimum step and are then solved from the last state (without
    # the retry the first of them raises)
    assert starts["last state"] >= 5 and starts["predicted"] >= starts["last state"] - 2
    assert rec.solver_stats["rejected_newton"] == starts["predicted"]


def test_newton_failure_at_the_minimum_step_leaves_nothing(tmp_path, monkeypatch):
    def always_fails(disc, U, U_prev, T_K, dt_s, fixed, body_force, **kwargs):
        raise ConvergenceError(f"residual history [1.0, 2.0] at dt = {dt_s:g} s")

    monkeypatch.setattr(fea.fem.stepping, "solve_step", always_fails)
    cache = SimulationCache(tmp_path / "cache")
    settings = {"problem": "free_block", "nx": 1, "ny_active": 1}
    with pytest.raises(ConvergenceError, match=r"minimum step 0.001 s from t = 0 s \(T = \d+\.\d+ C\).*"
                                               r"residual history \[1.0, 2.0\]"):
        simulate_cached("hydrogel", settings, HOLD, cache)
    assert not list((tmp_path / "cache").rglob("*.h5"))


@pytest.mark.parametrize("mapping, message", [
    ({"problem": "slab"}, r"'problem' = 'slab'; expected one of \['free_block', 'substrate_layer', 'bilayer'\]"),
    ({"active_thickness_m": -1e-4}, r"'active_thickness_m' = -0.0001 is out of range; expected a value in \[1e-06, 0.01\]"),
    ({"nx": 0}, r"'nx' = 0 is out of range"),
    ({"min_dt_fraction": 0.0}, r"'min_dt_fraction' = 0.0 is out of range; expected a value in \[0.001, 10.0\]"),
    ({"diffusivity_cold_m2_s": 0.0}, r"'diffusivity_cold_m2_s' = 0.0 is out of range; expected a value in \[1e-13, 1e-07\]"),
    ({"diffusivity_hot_m2_s": 1e300}, r"'diffusivity_hot_m2_s' = 1e\+300 is out of range; expected a value in \[1e-13, 1e-07\]"),
    ({"max_dt_s": 1e-300}, r"'max_dt_s' = 1e-300 is out of range; expected a value in \[1.0, 1000000.0\]"),
    ({"nx": 16.0}, r"'nx' must be an integer, got 16.0 \(a float; write 16, without a decimal point\)"),
    ({"ny_active": True}, r"'ny_active' must be an integer, got True"),
    ({"length_m": "long"}, "'length_m' must be a number, got 'long'"),
    ({"time_rtol": 0.0}, r"'time_rtol' = 0.0 is out of range; expected a value in \[1e-06, 0.1\]"),
    ({"time_rtol": 0.5}, r"'time_rtol' = 0.5 is out of range; expected a value in \[1e-06, 0.1\]"),
    ({"kinematics": "plane_stress"},
     r"'kinematics' = 'plane_stress'; expected one of \['generalised_plane_strain', 'plane_strain'\]"),
    ({"mixing": "smeared"}, r"'mixing' = 'smeared'; expected one of \['pointwise', 'projected'\]"),
    ({"diffusivity_passive_m2_s": -1e-9},
     r"'diffusivity_passive_m2_s' = -1e-09 is out of range; expected a value in \[1e-13, 1e-07\]"),
    ({"max_dT_K": 0}, r"'max_dT_K' = 0.0 is out of range"),
    ({"volume_viscosity_Pa_s": -1.0},
     r"'volume_viscosity_Pa_s' = -1.0 is out of range; expected a value in \[0.0, 1000000000.0\]"),
    ({"volume_viscosity_Pa_s": 1e12}, r"'volume_viscosity_Pa_s' = 1000000000000.0 is out of range"),
    ({"colour": "red"}, r"unknown hydrogel setting\(s\) \['colour'\]"),
])
def test_bad_settings(mapping, message):
    with pytest.raises(SettingsError, match=message):
        HydrogelSettings.from_mapping(mapping)


def test_curvature_fit():
    theta = np.linspace(-0.3, 0.3, 21)
    R = 0.05
    down = np.column_stack([R * np.sin(theta), R * np.cos(theta)])  # centre below: ends bend down
    assert fit_curvature(down) == pytest.approx(-1 / R, rel=1e-4)
    assert fit_curvature(down * [1, -1]) == pytest.approx(1 / R, rel=1e-4)
    straight = np.column_stack([np.linspace(0, 1e-3, 9), np.full(9, 1e-4)])
    assert fit_curvature(straight) == 0.0


def test_bilayer_bends_the_physical_way_when_cooled():
    # 1 h ramp from 50 C to 35 C, then a 1 h hold: pNIPAM (on top) swells, the ends bend down.
    schedule = Schedule([0.0, 3600.0, 7200.0], [50.0, 35.0, 35.0])
    settings = HydrogelSettings(problem="bilayer", nx=8, output_dt_s=1800.0)
    rec = simulate_hydrogel(schedule, settings)
    area_active, area_passive, curvature = rec.shape.T
    # drained equilibrium at 50 C, 0.15 K above T_cure: pNIPAM slightly shrunk, the ends slightly up
    assert 0.0 < curvature[0] < 5.0
    assert curvature[-1] < -50.0  # 1/m: ends down, the swollen active layer on the convex side
    assert area_active[-1] > 1.05 * area_active[0]  # the active layer swelled
    # with its own diffusivity pAAm stays close to its cured size (it shrank 9 % with pNIPAM's D)
    assert abs(area_passive / area_passive[0] - 1).max() < 0.02
    assert area_active[-1] + area_passive[-1] > area_active[0] + area_passive[0]  # net uptake from the bath
    assert rec.solver_stats["rejected_newton"] == 0


def test_drained_bilayer_curvature_matches_timoshenko_and_converges():
    from fea.fem.material import T_CURE_K
    from fea.verify import drained_bilayer_curvature, timoshenko_curvature

    T = T_CURE_K - 1.0
    reference = timoshenko_curvature(T, 1e-4, 1e-4)
    coarse = drained_bilayer_curvature(T, 16, 2)
    fine = drained_bilayer_curvature(T, 32, 4)
    assert coarse < 0 and fine < 0  # cooled: ends down
    assert abs(-fine / reference - 1) < 0.05
    assert abs(fine / coarse - 1) < 0.01  # mesh converged to under 1 %


def test_default_minimum_step_respects_the_oscillation_bound():
    from fea.fem.material import T_CURE_K, collective_diffusivity
    from fea.plants.hydrogel import minimum_step

    s = HydrogelSettings(problem="bilayer")
    h = min(s.active_thickness_m / s.ny_active, s.passive_thickness_m / s.ny_passive)
    assert minimum_step(s) >= 0.2 * h**2 / collective_diffusivity(T_CURE_K, PNIPAM)


def test_passive_layer_has_its_own_temperature_independent_diffusivity():
    from fea.fem.material import collective_diffusivity

    passive, active = HydrogelSettings(diffusivity_passive_m2_s=2e-9).layers()
    assert passive.diffusivity(293.15) == passive.diffusivity(338.15) == 2e-9
    assert active.diffusivity(293.15) < 2e-11 < 8e-11 < active.diffusivity(338.15)  # pNIPAM keeps its sigmoid
    # the default sits in the measured range of pAAm's collective diffusivity, 1e-12 to 1e-11 m^2/s
    default_passive = HydrogelSettings().layers()[0]
    assert 1e-12 < collective_diffusivity(323.0, default_passive) < 1e-11


def test_stability_report_counts_points_past_the_spinodal():
    from fea.fem.assembly import discretise
    from fea.fem.mesh import layered_rectangle
    from fea.plants.hydrogel import stability_report

    mesh = layered_rectangle(1e-4, [1e-4], nx=1, ny_per_layer=1)
    disc = discretise(mesh, [PNIPAM])
    U = np.zeros(disc.n_dof)
    J = PNIPAM.phi0 / 0.40  # phi = 0.40 everywhere, in plane strain
    U[disc.dofs.u] = ((np.sqrt(J) - 1.0) * mesh.nodes).ravel()
    hot = stability_report(disc, U, 338.15)  # chi = 1.04: spinodal at phi = 0.52
    cold = stability_report(disc, U, 293.15)  # chi = 0.81: spinodal at phi = 0.38
    assert "pNIPAM: 9 of 9 points past the spinodal phi < 0.52" in hot and "smallest phi 0.4000" in hot
    assert "pNIPAM: 0 of 9 points past the spinodal phi < 0.377" in cold


def test_a_failed_run_reports_its_distance_from_the_spinodal(monkeypatch):
    def always_fails(disc, U, U_prev, T_K, dt_s, fixed, body_force, **kwargs):
        raise ConvergenceError("residual history [1.0]")

    monkeypatch.setattr(fea.fem.stepping, "solve_step", always_fails)
    settings = HydrogelSettings(problem="free_block", nx=1, ny_active=1)
    with pytest.raises(ConvergenceError, match=r"last accepted state at \d\d\.\d\d C: pNIPAM: 0 of 9 points past "
                                               r"the spinodal phi < 0\.\d{4} \(smallest phi 0\.\d{4}\)"):
        simulate_hydrogel(HOLD, settings)


# the six-parameter box's sharpest corner (T_low 20, t_cool 2 h, T_high 65, t_heat 0.5 h, both eta 1/32):
# 50 -> 20 C in 225 s, hold to 2 h, 20 -> 65 C in 56.25 s, hold to 2.5 h
FASTEST = Schedule([0.0, 225.0, 7200.0, 7256.25, 9000.0], [50.0, 20.0, 20.0, 65.0, 65.0])


def _fastest_cycle_block(mixing: str):
    schedule = FASTEST
    settings = HydrogelSettings(problem="free_block", length_m=4e-4, active_thickness_m=1e-4, nx=4, ny_active=4,
                                mixing=mixing)
    return simulate_hydrogel(schedule, settings)


def test_projected_mixing_survives_the_fastest_heating_and_ends_at_free_swelling():
    rec = _fastest_cycle_block("projected")
    ratio = rec.shape[:, 0] / 4e-8
    # after the 30 min hold at 65 C: free 3-D swelling -1.4149 % (docs/fea.md), so the area is (1 - 0.014149)^2
    assert ratio[-1] == pytest.approx((1 - 0.014149) ** 2, rel=1e-4)
    assert rec.solver_stats["stretch_z"][-1] == pytest.approx(1 - 0.014149, rel=1e-4)


def test_pointwise_mixing_stalls_on_the_fastest_heating_and_says_why():
    # fast heating drives pNIPAM past its spinodal; the pointwise form stalls even with the volume
    # viscosity (sub-element volume modes, docs/fea.md), and the error names the spinodal
    with pytest.raises(ConvergenceError, match=r"pNIPAM: [1-9][0-9]* of [0-9]+ points past the spinodal"):
        _fastest_cycle_block("pointwise")


def _free_swelling_stretch_3d(T_K: float) -> float:
    """Free 3-D swelling stretch relative to the cured state, from the free energy written out here."""
    from scipy.optimize import brentq

    R, Omega, G = 8.314462618, 1.8e-5, 2320.0

    def chi(T):
        return 0.8031 + (1.0483 - 0.8031) * 0.5 * (1 + np.tanh((T - 318.0) / 8.0))

    phi0 = brentq(lambda p: np.log1p(-p) + p + chi(323.0) * p * p, 1e-6, 1 - 1e-9, xtol=1e-15)

    def stress(lam):  # P_11 / lam^2 of diag(lam, lam, lam) with mu = 0
        phi = phi0 / lam**3
        return R * T_K / Omega * (np.log1p(-phi) + phi + chi(T_K) * phi**2) + G * (1 / lam - 1 / lam**3)

    return brentq(stress, phi0 ** (1 / 3) * 1.0001, 3.0, xtol=1e-15)


@pytest.mark.parametrize("T_C", [0.0, 20.0, 65.0, 100.0])
def test_runs_start_in_drained_equilibrium_anywhere_in_the_bath_range(T_C):
    from fea.fem.assembly import deformation_gradient
    from fea.plants.hydrogel import build_problem, initial_state

    settings = HydrogelSettings(problem="free_block", length_m=2e-4, active_thickness_m=1e-4, nx=2, ny_active=2)
    problem = build_problem(settings)
    U = initial_state(problem.disc, problem.fixed, T_C + 273.15)
    F = deformation_gradient(problem.disc, U)
    lam = _free_swelling_stretch_3d(T_C + 273.15)
    if T_C == 20.0:
        assert lam - 1 == pytest.approx(0.0849, abs=5e-4)  # docs/design.md: about +8.5 % at 20 C
    np.testing.assert_allclose(F, np.broadcast_to(lam * np.eye(2), F.shape), atol=1e-9)
    assert problem.disc.dofs.stretch_z(U) == pytest.approx(lam, rel=1e-9)


@pytest.mark.parametrize("T_C, sign", [(0.0, -1.0), (100.0, 1.0)])
def test_bilayer_drained_start_bends_the_active_layer_outwards_when_cold(T_C, sign):
    from fea.plants.hydrogel import build_problem, initial_state

    settings = HydrogelSettings(problem="bilayer", nx=4, ny_active=1, ny_passive=1)
    problem = build_problem(settings)
    U = initial_state(problem.disc, problem.fixed, T_C + 273.15)
    x = problem.mesh.nodes + U[: 2 * problem.mesh.n_nodes].reshape(-1, 2)
    curvature = fit_curvature(x[problem.interface])
    assert np.sign(curvature) == sign and abs(curvature) > 10.0  # 1/m: a 2 mm strip visibly bent


def test_bilayer_survives_the_fastest_cycle_of_the_box():
    # eta = 1/32 ramps 20 <-> 65 C (45 K in 56 s) with the shortest hot half-cycle: the corner of the
    # waveform box where swollen pNIPAM is heated past its spinodal (benchmarks/studies/robustness_fea.py, run 2)
    from analysis.cycle.waveforms import ETA_MIN, build_schedule

    schedule = build_schedule(np.array([[20.0, 2.0, ETA_MIN, 65.0, 0.5, ETA_MIN]]), "six", 50.0)
    settings = HydrogelSettings(problem="bilayer", nx=8, ny_active=2, ny_passive=2, output_dt_s=600.0)
    rec = simulate_hydrogel(schedule, settings)
    curvature = rec.shape[:, 2]
    assert np.all(np.isfinite(rec.shape))
    assert curvature.min() < -100.0  # bent strongly by the swollen pNIPAM at 20 C
    assert rec.solver_stats["steps"] > 50
