"""Adaptive (RLS) local models: closed forms, the online Gamma of eq. 2.6, the rebase of eq. 2.8, streaming."""

import numpy as np
import pytest
from sklearn.base import clone

from analysis.features.fourier import evaluate_series
from analysis.model.adaptive import AdaptiveActuatorModel, AdaptiveLocomotionModel
from analysis.model.chained import ChainedModel
from analysis.model.data import PhaseSamples, nominal_rate_series, resample_cycles
from analysis.model.local import LimitCycle
from analysis.model.windows import window_centres, window_members


def _first_cycles(samples: PhaseSamples, n_cycles: int) -> PhaseSamples:
    groups = np.unique(samples.group)[:n_cycles]
    return samples.subset(np.isin(samples.group, groups))


def _restart(model, like):
    """``model`` back to zero weights and ``P_0``, with the scales of ``like`` (fit takes them from its first batch)."""
    model.x_scale_, model.y_scale_ = like.x_scale_, like.y_scale_
    model.weights_[:] = 0.0
    model.covariance_[:] = np.eye(model.weights_.shape[1]) * model.initial_covariance
    model.mean_sum_[:], model.mean_count_[:], model.window_updates_[:] = 0.0, 0, 0
    model.psi_[:] = 0.0
    model.samples_seen_ = 0
    return model


def _locomotion_regressors(r, r_dot, theta_r, theta_rdot):
    """[1, delta, delta_dot, delta (x) delta_dot] of eq. 2.4, written out for d = 2."""
    d, dd = r - theta_r, r_dot - theta_rdot
    return np.column_stack([np.ones(len(r)), d, dd, d[:, 0] * dd[:, 0], d[:, 0] * dd[:, 1], d[:, 1] * dd[:, 0],
                            d[:, 1] * dd[:, 1]])


def _actuator_regressors(r, u, theta_r, theta_u):
    d, du = r - theta_r, u - theta_u
    return np.column_stack([np.ones(len(r)), d, du, d[:, 0] * du, d[:, 1] * du])


@pytest.mark.parametrize("lam", [1.0, 0.999])
def test_window_weights_are_the_weighted_ridge_of_the_window(swimmer_dataset, lam):
    """Each window's weights: ridge with penalty 1/delta on RMS-scaled columns, weights lam^(age in the window)."""
    samples = _first_cycles(swimmer_dataset["train_samples"], 6)
    delta = 5.0
    raw = {"samples_per_cycle": None}  # every sample updates the filters, as the reference below
    loc = AdaptiveLocomotionModel(n_windows=12, window_width=2.0, coefficient_order=4, lambda_rls=lam,
                                  initial_covariance=delta, **raw).fit(samples)
    act = AdaptiveActuatorModel(n_windows=12, window_width=2.0, coefficient_order=4, lambda_rls=lam,
                                initial_covariance=delta, **raw).fit(samples, limit_cycle=loc.limit_cycle_)
    centres = window_centres(12)
    theta_r, theta_u = loc.limit_cycle_.predict(centres)
    theta_rdot = evaluate_series(nominal_rate_series(samples, loc.limit_cycle_.order), centres)
    members = window_members(samples.phase, 12, 2.0)
    # the scales: RMS over every (sample, window) pair of the stream
    pairs_loc = np.vstack([_locomotion_regressors(samples.r[members[m]], samples.r_dot[members[m]], theta_r[m],
                                                  theta_rdot[m]) for m in range(12)])
    pairs_act = np.vstack([_actuator_regressors(samples.r[members[m]], samples.u[members[m]], theta_r[m], theta_u[m])
                           for m in range(12)])
    for model, pairs, make, target in (
            (loc, pairs_loc, lambda m: _locomotion_regressors(samples.r[members[m]], samples.r_dot[members[m]],
                                                              theta_r[m], theta_rdot[m]), samples.xi),
            (act, pairs_act, lambda m: _actuator_regressors(samples.r[members[m]], samples.u[members[m]], theta_r[m],
                                                            theta_u[m]), samples.r_dot)):
        sx = np.sqrt((pairs**2).mean(0))
        sx[0] = 1.0
        sy = np.sqrt((np.vstack([target[members[m]] for m in range(12)]) ** 2).mean(0))
        for m in range(12):
            X, Y = make(m) / sx, target[members[m]] / sy
            age = lam ** (len(X) - 1 - np.arange(len(X)))
            A = (X * age[:, None]).T @ X + lam ** len(X) * np.eye(X.shape[1]) / delta
            w = np.linalg.solve(A, (X * age[:, None]).T @ Y) / sx[:, None] * sy[None, :]
            np.testing.assert_allclose(model.window_coef_[m], w, rtol=1e-7, atol=1e-9 * np.abs(w).max())
        assert model.window_updates_.sum() == members.sum()


def test_online_gamma_is_eq_2_6_of_the_a_priori_predictions(swimmer_dataset):
    """Replay: each scored sample's prediction is that of the model fitted on the samples before it."""
    samples = _first_cycles(swimmer_dataset["train_samples"], 3)
    keep = np.arange(0, samples.n, 9)  # a short stream: 3 cycles, every 9th sample
    stream = samples.subset(np.isin(np.arange(samples.n), keep))
    lam_g = 0.9
    kw = dict(n_windows=6, window_width=2.0, coefficient_order=2, lambda_rls=0.95, lambda_gamma=lam_g,
              samples_per_cycle=None)
    full = AdaptiveLocomotionModel(**kw).fit(stream)
    psi_d = psi_t = 0.0
    members = window_members(stream.phase, 6, 2.0)
    centres = window_centres(6)
    theta_r, _ = full.limit_cycle_.predict(centres)
    theta_rdot = evaluate_series(full.rdot_ref_series_, centres)
    for i in range(stream.n):
        ms = np.flatnonzero(members[:, i])
        if i > 0:
            seen = stream.subset(np.arange(stream.n) < i)
            ref = AdaptiveLocomotionModel(**kw).fit(seen, limit_cycle=full.limit_cycle_,
                                                    rdot_series=full.rdot_ref_series_)
            _restart(ref, full).partial_fit(seen)
            counts = members[ms, :i].sum(1)
            if np.all(counts > 0):
                x = _locomotion_regressors(np.repeat(stream.r[i:i + 1], len(ms), 0),
                                           np.repeat(stream.r_dot[i:i + 1], len(ms), 0), theta_r[ms], theta_rdot[ms])
                pred = np.mean([x[j] @ ref.window_coef_[m] for j, m in enumerate(ms)], axis=0)
                base = np.mean([stream.xi[:i][members[m, :i]].mean(0) for m in ms], axis=0)
                psi_d = lam_g * psi_d + np.linalg.norm(pred - stream.xi[i])
                psi_t = lam_g * psi_t + np.linalg.norm(base - stream.xi[i])
    assert psi_t > 0
    assert full.online_gamma_ == pytest.approx(1 - psi_d / psi_t, rel=1e-9)


def test_partial_fit_in_chunks_equals_one_fit(swimmer_dataset):
    samples = _first_cycles(swimmer_dataset["train_samples"], 4)
    whole = AdaptiveActuatorModel(lambda_rls=0.9, samples_per_cycle=None).fit(samples)  # chunks of raw samples
    split = _restart(clone(whole).fit(samples), whole)
    idx = np.arange(samples.n)
    for lo, hi in ((0, 300), (300, 301), (301, samples.n)):
        split.partial_fit(samples.subset((idx >= lo) & (idx < hi)))
    np.testing.assert_allclose(split.weights_, whole.weights_, rtol=0, atol=1e-12 * np.abs(whole.weights_).max())
    np.testing.assert_allclose(split.covariance_, whole.covariance_, rtol=1e-12, atol=1e-15)
    assert split.online_gamma_ == pytest.approx(whole.online_gamma_, rel=1e-12)
    assert split.samples_seen_ == whole.samples_seen_ == samples.n


def test_rebase_sets_the_intercept_to_the_old_prediction_at_the_new_gait(swimmer_dataset):
    """Eq. 2.8: w'[0] = [1, dtheta, dtheta_dot, dtheta (x) dtheta_dot] . w; the rest and P unchanged."""
    samples = _first_cycles(swimmer_dataset["train_samples"], 5)
    model = AdaptiveLocomotionModel(n_windows=24, coefficient_order=8).fit(samples)
    before_w, before_P = model.weights_.copy(), model.covariance_.copy()
    before_coef = model.window_coef_.copy()
    new_cycle = LimitCycle().fit(_first_cycles(swimmer_dataset["test_samples"], 5))
    new_rate = nominal_rate_series(_first_cycles(swimmer_dataset["test_samples"], 5), new_cycle.order)
    centres = window_centres(24)
    old_r, _ = model.limit_cycle_.predict(centres)
    old_rdot = evaluate_series(model.rdot_ref_series_, centres)
    new_r, _ = new_cycle.predict(centres)
    new_rdot = evaluate_series(new_rate, centres)
    model.rebase(new_cycle, new_rate)
    d, dd = new_r - old_r, new_rdot - old_rdot
    x = np.column_stack([np.ones(24), d, dd, (d[:, :, None] * dd[:, None, :]).reshape(24, 4)])
    np.testing.assert_allclose(model.window_coef_[:, 0], np.einsum("mp,mpq->mq", x, before_coef), rtol=1e-10,
                               atol=1e-14)
    np.testing.assert_array_equal(model.weights_[:, 1:], before_w[:, 1:])
    np.testing.assert_array_equal(model.covariance_, before_P)
    assert model.limit_cycle_ is new_cycle and np.isnan(model.online_gamma_) and model.mean_count_.sum() == 0


def test_rls_model_on_the_swimmer_matches_the_batch_model_and_composes(swimmer_dataset, tmp_path):
    from analysis.model.io import load_model, save_model

    train, test = swimmer_dataset["train_samples"], swimmer_dataset["test_samples"]
    rls = ChainedModel(LimitCycle(), AdaptiveActuatorModel(), AdaptiveLocomotionModel()).fit(train)
    batch = ChainedModel().fit(train)
    assert rls.actuator_.score(test) > 0.98 and rls.locomotion_.score(test) > 0.98
    assert rls.score(test) > batch.score(test) - 0.02
    params = swimmer_dataset["test"][0].cycle_params
    ref = swimmer_dataset["test"][0].dx_percent[1:]
    pred = rls.simulate(params, "symmetric", 50.0).cycle_dx_percent[0, 1:]
    assert np.abs(pred - ref).sum() / np.abs(ref).sum() < 0.05  # ground truth: the simulated displacement
    save_model(rls, tmp_path / "m.h5")
    back = load_model(tmp_path / "m.h5")
    np.testing.assert_array_equal(back.predict(test), rls.predict(test))
    back.locomotion_.partial_fit(test)
    rls.locomotion_.partial_fit(test)
    np.testing.assert_array_equal(back.locomotion_.weights_, rls.locomotion_.weights_)


@pytest.mark.parametrize("key,value,match", [
    ("lambda_rls", 0.0, r"lambda_rls must be a forgetting factor in \(0, 1\], got 0.0"),
    ("lambda_rls", 1.01, r"lambda_rls must be a forgetting factor in \(0, 1\], got 1.01"),
    ("lambda_gamma", -1, r"lambda_gamma must be a forgetting factor"),
    ("initial_covariance", 0.0, r"initial_covariance must be a finite number > 0, got 0.0"),
    ("n_windows", 2, r"n_windows must be an integer >= 3"),
])
def test_bad_hyperparameters_are_named(swimmer_dataset, key, value, match):
    with pytest.raises(ValueError, match=match):
        AdaptiveLocomotionModel(**{key: value}).fit(swimmer_dataset["test_samples"])


def test_the_fit_step_fits_and_saves_the_rls_model(swimmer_dataset, tmp_path, swimmer_run):
    """model.estimator: rls through the workflow's fit step (analysis.pipeline.steps.fit.fit_iteration)."""
    from analysis.features.extract import write_features
    from analysis.model.io import load_model
    from analysis.pipeline.steps.fit import fit_iteration

    paths = {}
    for role in ("train", "test"):
        paths[role] = []
        for f in swimmer_dataset[role][:3]:
            path = tmp_path / f"{f.sim_id}.h5"
            write_features(path, f)
            paths[role].append(str(path))
    model_config = swimmer_run({"model": {"estimator": "rls", "lambda_rls": 0.98,
                                          "rls_samples_per_cycle": 120}})["model"]  # a quick fit
    metrics = fit_iteration(paths["train"], paths["test"], model_config, tmp_path / "model.h5",
                            tmp_path / "metrics.json")
    model = load_model(tmp_path / "model.h5")
    assert isinstance(model.locomotion_, AdaptiveLocomotionModel) and model.locomotion_.lambda_rls == 0.98
    assert metrics.alpha_actuator is None and metrics.gamma_xi > 0.9
    assert metrics.gamma_xi == pytest.approx(model.score(PhaseSamples.from_features(swimmer_dataset["test"][:3])))



def test_a_saved_adaptive_model_carries_on_its_stream_exactly(swimmer_dataset, tmp_path):
    """The fit_adaptive step loads iteration k - 1's model.h5 and updates it: the loaded model must resume the
    stream as the model in memory does (integer counters stay integers, every array bit for bit)."""
    from analysis.model.io import load_model, save_model

    train = swimmer_dataset["train_samples"]
    first, more = _first_cycles(train, 3), train.subset(np.isin(train.group, np.unique(train.group)[3:5]))
    model = ChainedModel(LimitCycle(), AdaptiveActuatorModel(n_windows=12, coefficient_order=4, samples_per_cycle=96),
                         AdaptiveLocomotionModel(n_windows=12, coefficient_order=4, samples_per_cycle=96)).fit(first)
    save_model(model, tmp_path / "model.h5")
    loaded = load_model(tmp_path / "model.h5")
    assert isinstance(loaded.locomotion_.samples_seen_, int)
    model.partial_fit(more)
    loaded.partial_fit(more)
    for a, b in ((model.actuator_, loaded.actuator_), (model.locomotion_, loaded.locomotion_)):
        np.testing.assert_array_equal(a.weights_, b.weights_)
        np.testing.assert_array_equal(a.covariance_, b.covariance_)
        assert a.online_gamma_ == b.online_gamma_ and a.samples_seen_ == b.samples_seen_

# --- the data sampling rate in phase (samples_per_cycle) --------------------------------------------------------


def test_resample_cycles_interpolates_each_cycle_on_the_phase_grid(swimmer_dataset):
    samples = _first_cycles(swimmer_dataset["train_samples"], 3)
    n = 96
    out = resample_cycles(samples, n)
    grid = 2 * np.pi * (np.arange(n) + 0.5) / n
    for g in np.unique(samples.group):
        raw, new = samples.subset(samples.group == g), out.subset(out.group == g)
        np.testing.assert_array_equal(new.phase, grid)  # a complete cycle: every grid phase
        for field in ("r", "r_dot", "xi"):
            for j in range(getattr(raw, field).shape[1]):
                np.testing.assert_allclose(getattr(new, field)[:, j],
                                           np.interp(grid, raw.phase, getattr(raw, field)[:, j]), rtol=0, atol=0)
        np.testing.assert_allclose(new.u, np.interp(grid, raw.phase, raw.u), rtol=0, atol=0)
    assert list(np.unique(out.group)) == list(np.unique(samples.group))
    # a partial cycle gives only the grid phases it covers; cycle by cycle = all at once
    half = samples.subset((samples.group == samples.group[0]) & (samples.phase < np.pi))
    part = resample_cycles(half, n)
    assert part.phase.min() == grid[0] and np.pi <= part.phase.max() < np.pi + 2 * np.pi / n + np.diff(half.phase).max()
    each = [resample_cycles(samples.subset(samples.group == g), n) for g in np.unique(samples.group)]
    np.testing.assert_array_equal(np.concatenate([e.r for e in each]), out.r)


@pytest.mark.parametrize("lam", [0.999, 0.995])  # at 0.99 the covariance bound acts on this short stream
def test_samples_per_cycle_sets_the_memory_in_cycles(swimmer_dataset, lam):
    """N samples per cycle: each window gets N w / M updates per cycle, so a sample c cycles old weighs
    lam^(c N w / M) relative to the same phase in the newest cycle (closed-form weighted ridge)."""
    samples = _first_cycles(swimmer_dataset["train_samples"], 5)
    M, w, N, delta = 12, 2.0, 120, 5.0
    per = int(N * w / M)  # 20 updates per window and cycle
    kw = dict(n_windows=M, window_width=w, coefficient_order=4, lambda_rls=lam, initial_covariance=delta)
    loc = AdaptiveLocomotionModel(samples_per_cycle=N, **kw).fit(samples)
    raw = AdaptiveLocomotionModel(samples_per_cycle=None, **kw).fit(samples, limit_cycle=loc.limit_cycle_, rdot_series=loc.rdot_ref_series_)
    assert np.all(loc.window_updates_ == 5 * per)
    assert not np.all(raw.window_updates_ == raw.window_updates_[0])  # the record's grid: uneven per window
    stream = resample_cycles(samples, N)
    cycle = np.searchsorted(np.unique(stream.group), stream.group)
    centres = window_centres(M)
    theta_r, _ = loc.limit_cycle_.predict(centres)
    theta_rdot = evaluate_series(loc.rdot_ref_series_, centres)
    members = window_members(stream.phase, M, w)
    sx, sy = loc.x_scale_, loc.y_scale_
    for m in range(M):
        X = _locomotion_regressors(stream.r[members[m]], stream.r_dot[members[m]], theta_r[m], theta_rdot[m]) / sx
        Y = stream.xi[members[m]] / sy
        age = len(X) - 1 - np.arange(len(X))
        c = cycle[members[m]]
        # the j-th update of a window in the cycle c cycles before the last is (4 - c) per + (per - 1 - j) old
        np.testing.assert_array_equal(age, (4 - c) * per + (per - 1 - (np.arange(len(X)) % per)))
        weight = lam ** age
        np.testing.assert_allclose(weight[c == 0].sum() / weight[c == 4].sum(), lam ** (4 * per), rtol=1e-12)
        A = (X * weight[:, None]).T @ X + lam ** len(X) * np.eye(X.shape[1]) / delta
        coef = np.linalg.solve(A, (X * weight[:, None]).T @ Y) / sx[:, None] * sy[None, :]
        np.testing.assert_allclose(loc.window_coef_[m], coef, rtol=1e-7, atol=1e-9 * np.abs(coef).max())


def test_samples_per_cycle_streams_cycle_by_cycle_as_at_once(swimmer_dataset):
    samples = _first_cycles(swimmer_dataset["train_samples"], 4)
    whole = AdaptiveActuatorModel(lambda_rls=0.9, samples_per_cycle=96).fit(samples)
    split = _restart(clone(whole).fit(samples), whole)
    for g in np.unique(samples.group):
        split.partial_fit(samples.subset(samples.group == g))
    np.testing.assert_allclose(split.weights_, whole.weights_, rtol=0, atol=1e-12 * np.abs(whole.weights_).max())
    assert split.online_gamma_ == pytest.approx(whole.online_gamma_, rel=1e-12)
    assert split.samples_seen_ == whole.samples_seen_ == 4 * 96


@pytest.mark.parametrize("value", [0, 47, 1.5, True, "96", 100_001])
def test_bad_samples_per_cycle_is_named(swimmer_dataset, value):
    samples = _first_cycles(swimmer_dataset["train_samples"], 2)
    with pytest.raises(ValueError, match="adaptive locomotion model: samples_per_cycle must be null or an integer"):
        AdaptiveLocomotionModel(samples_per_cycle=value).fit(samples)
