"""Rebasing a carried adaptive model onto a new box centre (model.rebase: exact, zeroth)."""

import copy

import numpy as np

from analysis.model.chained import chained_model_from_config, rebase_chained


def test_exact_rebase_keeps_the_predictions_and_zeroth_keeps_only_the_intercept(swimmer_dataset, swimmer_run):
    # a quarter of the default filter samples: the identities hold for any fit, at a quarter of the cost
    run = swimmer_run({"model": {"estimator": "rls", "rls_samples_per_cycle": 120}})
    model = chained_model_from_config(run["model"]).fit(swimmer_dataset["train_samples"])
    test = swimmer_dataset["test_samples"]
    before = model.actuator_.predict(test), model.locomotion_.predict(test)
    exact, zeroth = copy.deepcopy(model), copy.deepcopy(model)
    centre = np.array([25.0, 60.0, 5.0, 0.2])
    rebase_chained(exact, centre, "symmetric", 50.0, "exact")
    rebase_chained(zeroth, centre, "symmetric", 50.0, "zeroth")
    np.testing.assert_allclose(exact.actuator_.predict(test), before[0], rtol=0, atol=1e-10 * np.abs(before[0]).max())
    # the locomotion model's terms are smoothed across phase about theta(phi): equal to the smoothing error
    assert np.abs(exact.locomotion_.predict(test) - before[1]).max() < 2e-3 * np.abs(before[1]).max()
    np.testing.assert_allclose(zeroth.locomotion_.window_coef_[:, 0], exact.locomotion_.window_coef_[:, 0],
                               rtol=1e-8, atol=1e-12 * np.abs(exact.locomotion_.window_coef_).max())
    np.testing.assert_array_equal(zeroth.locomotion_.window_coef_[:, 1:], model.locomotion_.window_coef_[:, 1:])
    for part in (exact.actuator_, exact.locomotion_):
        for P in part.covariance_:
            np.linalg.cholesky(P)
