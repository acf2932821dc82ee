"""Ground-truth checks of the local models on the default swimmer (acceptance budget)."""

import dataclasses

import numpy as np
import pytest

from analysis.model.forms import FreeForm
from analysis.model.metrics import one_step_gammas
from analysis.model.local import ActuatorModel, LimitCycle, LocomotionModel, gamma
from analysis.model.windows import window_members
from analysis.model.data import PhaseSamples
from fea.plants.swimmer import local_connection


def connection_error(model: LocomotionModel) -> float:
    phase = np.linspace(0, 2 * np.pi, 240, endpoint=False)
    A = model.connection(phase)
    truth = local_connection(model.limit_cycle_.predict(phase)[0])
    return float(np.mean(np.linalg.norm(A - truth, axis=(1, 2)) / np.linalg.norm(truth, axis=(1, 2))))


def test_connection_matches_the_truth(fitted_model):
    err = connection_error(fitted_model.locomotion_)
    assert err <= 0.10, err


def test_free_form_cannot_identify_the_connection(swimmer_dataset):
    # Documented limitation: with one sluggish input, dr and drdot are collinear in a window.
    free = LocomotionModel(form=FreeForm()).fit(swimmer_dataset["train_samples"])
    assert connection_error(free) > 0.5
    assert free.score(swimmer_dataset["test_samples"]) > 0.5  # it still predicts xi


def test_actuator_recovers_the_joint_dynamics(fitted_model, swimmer_dataset):
    # Truth: r_dot = c (g (u - ref) - r), so E_r = -diag(c) and E_u = c g in every window.
    s = swimmer_dataset["settings"]
    c = np.asarray(s.joint_rate_per_h) / 3600
    g = np.asarray(s.gain_rad_per_C)
    phase = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    u = np.full(48, 30.0)
    a_lo, E = fitted_model.actuator_.affine_terms(phase, u - 1.0)
    a_hi, _ = fitted_model.actuator_.affine_terms(phase, u + 1.0)
    E_r = E.mean(0)
    E_u = ((a_hi - a_lo) / 2.0).mean(0)  # the default model is linear in u: exact difference
    np.testing.assert_allclose(E_r, -np.diag(c), atol=0.1 * c.max())
    np.testing.assert_allclose(E_u, c * g, rtol=0.1)


def test_gammas_on_held_out_simulations(fitted_model, swimmer_dataset):
    scores = one_step_gammas(fitted_model, swimmer_dataset["test_samples"])
    assert scores["gamma_r_dot"] >= 0.5 and scores["gamma_xi"] >= 0.5, scores
    assert scores["gamma_xi"] <= 1.0


def test_gamma_definition():
    truth = np.array([[1.0, 0.0], [0.0, 2.0]])
    assert gamma(truth, truth + 1, truth) == 1.0
    assert gamma(truth + 1, truth + 1, truth) == 0.0
    assert gamma(truth + 0.5, truth + 1, truth) == pytest.approx(0.5)


def test_windows_overlap_and_cover_the_circle():
    phase = np.linspace(0, 2 * np.pi, 1000, endpoint=False)
    members = window_members(phase, 8, 2.0)
    assert np.all(members.sum(0) >= 2)  # width 2 spacings: every sample sits in two windows
    assert members[0, 0] and members[0, -1]  # window 0 wraps around 2 pi


def test_bad_samples_are_named():
    n = 50
    ok = dict(phase=np.linspace(0, 6, n), r=np.zeros((n, 2)), r_dot=np.zeros((n, 2)), u=np.zeros(n),
              xi=np.zeros((n, 3)), group=np.zeros(n))
    with pytest.raises(ValueError, match="'r' has 49 rows but 'phase' has 50"):
        PhaseSamples(**{**ok, "r": np.zeros((49, 2))})
    bad_u = ok["u"].copy()
    bad_u[7] = np.nan
    with pytest.raises(ValueError, match="'u' has a non-finite value in row 7"):
        PhaseSamples(**{**ok, "u": bad_u})
    with pytest.raises(ValueError, match=r"phase must lie in \[0, 2 pi\)"):
        PhaseSamples(**{**ok, "phase": np.linspace(0, 7, n)})


def test_sparse_window_and_too_few_cycles(swimmer_dataset):
    s = swimmer_dataset["train_samples"]
    sparse = s.subset(~((s.phase > 1.0) & (s.phase < 1.6)))
    with pytest.raises(ValueError, match=r"actuator model: phase window 5 \(centre 1.309 rad.*has 0 samples from 0 cycles.*Use fewer or wider"):
        ActuatorModel(n_windows=24, window_width=1.0, coefficient_order=6).fit(sparse)
    few = s.subset(np.isin(s.group, np.unique(s.group)[:4]))
    with pytest.raises(ValueError, match="10 folds needs at least 10 cycles, got 4"):
        ActuatorModel(n_windows=8, coefficient_order=3).fit(few)
    with pytest.raises(ValueError, match=r"coefficient_order must be an integer in \[0, 3\] for 8 windows, got 5"):
        ActuatorModel(n_windows=8, coefficient_order=5).fit(s)


def test_limit_cycle_is_the_phase_average(swimmer_dataset):
    s = swimmer_dataset["train_samples"]
    lc = LimitCycle(10).fit(s)
    members = window_members(s.phase, 24, 1.0)
    theta_r, _ = lc.predict(np.linspace(0, 2 * np.pi, 24, endpoint=False))
    means = np.stack([s.r[m].mean(0) for m in members])
    np.testing.assert_allclose(theta_r, means, atol=0.02 * np.ptp(s.r))


def test_body_length_travels_with_the_samples(swimmer_dataset):
    s = swimmer_dataset["train_samples"]
    assert s.body_length_m == 1.0 and s.subset(s.phase < 1.0).body_length_m == 1.0
    n = 10
    ok = dict(phase=np.linspace(0, 6, n), r=np.zeros((n, 2)), r_dot=np.zeros((n, 2)), u=np.zeros(n),
              xi=np.zeros((n, 3)), group=np.zeros(n))
    assert PhaseSamples(**ok, body_length_m=2e-3).body_length_m == 2e-3
    for bad in (0.0, -1.0, float("nan"), True):
        with pytest.raises(ValueError, match=r"'body_length_m' must be a finite length > 0 \(m\), got"):
            PhaseSamples(**ok, body_length_m=bad)
    train = swimmer_dataset["train"]
    other = dataclasses.replace(train[1], body_length_m=2e-3)
    with pytest.raises(ValueError, match=r"different body lengths \[0.002, 1.0\] m"):
        PhaseSamples.from_features([train[0], other])
