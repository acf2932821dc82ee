"""The RLS filter: padasip as an oracle, the closed form of weighted ridge, positive definiteness over 3e4 updates."""

import numpy as np
import pytest

padasip = pytest.importorskip("padasip")

from analysis.model.rls import RLSError, check_covariance, check_forgetting, rls_update  # noqa: E402


class Filter:
    """A filter of ``q`` outputs started from zero weights and ``P_0 = delta I``."""

    def __init__(self, n, q, lam, delta):
        self.w, self.P, self.lam, self.delta = np.zeros((n, q)), delta * np.eye(n), lam, delta

    def update(self, x, y):
        self.w, self.P, e = rls_update(self.w, self.P, x, y, self.lam, self.delta)
        return e


def _stream(n_samples, n, q, seed):
    """A persistently exciting stream (unit-scale regressors, so the covariance bound never acts)."""
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n_samples, n))
    W = rng.normal(size=(n, q))
    Y = X @ W + 0.01 * rng.normal(size=(n_samples, q))
    return X, Y


@pytest.mark.parametrize("lam", [0.99, 0.9, 1.0])
def test_single_filter_matches_padasip(lam):
    X, Y = _stream(3000, 9, 1, seed=1)
    delta = 10.0
    oracle = padasip.filters.FilterRLS(9, mu=lam, eps=1.0 / delta, w="zeros")
    bank = Filter(9, 1, lam, delta)
    worst = 0.0
    for x, y in zip(X, Y):
        oracle.adapt(y[0], x)
        bank.update(x, y)
        worst = max(worst, float(np.max(np.abs(bank.w[:, 0] - oracle.w))))
    assert worst < 1e-10
    assert np.max(np.abs(bank.P - oracle.R)) < 1e-10 * max(1.0, np.max(np.abs(oracle.R)))


def test_outputs_share_a_covariance_but_equal_independent_filters():
    X, Y = _stream(1000, 6, 3, seed=2)
    bank = Filter(6, 3, 0.97, 100.0)
    oracles = [padasip.filters.FilterRLS(6, mu=0.97, eps=0.01, w="zeros") for _ in range(3)]
    for x, y in zip(X, Y):
        bank.update(x, y)
        for j, o in enumerate(oracles):
            o.adapt(y[j], x)
    np.testing.assert_allclose(bank.w, np.column_stack([o.w for o in oracles]), rtol=0, atol=1e-10)


@pytest.mark.parametrize("lam", [1.0, 0.95])
def test_weights_are_the_exponentially_weighted_ridge_solution(lam):
    """Closed form: w_N = (sum lam^(N-i) x x^T + lam^N I / delta)^-1 sum lam^(N-i) x y^T."""
    X, Y = _stream(400, 5, 2, seed=3)
    delta = 3.0
    bank = Filter(5, 2, lam, delta)
    for x, y in zip(X, Y):
        bank.update(x, y)
    N = len(X)
    weights = lam ** (N - 1 - np.arange(N))
    A = (X * weights[:, None]).T @ X + lam**N * np.eye(5) / delta
    b = (X * weights[:, None]).T @ Y
    np.testing.assert_allclose(bank.w, np.linalg.solve(A, b), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(bank.P, np.linalg.inv(A), rtol=1e-8, atol=1e-14)


@pytest.mark.parametrize("lam,collinear", [(0.7, False), (0.7, True), (0.99, True)])
def test_covariance_stays_positive_definite_over_3e4_updates(lam, collinear):
    rng = np.random.default_rng(4)
    n, delta = 9, 1e3
    w = np.zeros((n, 3))
    P = delta * np.eye(n)
    w_true = rng.normal(size=(n, 3))
    min_eig, max_eig, asym = np.inf, 0.0, 0.0
    for i in range(30_000):  # 1e4 forgetting times at lam = 0.7, 300 at 0.99
        if collinear:  # a window whose regressors span two directions only: wind-up without the bound
            a, b = rng.normal(size=2)
            x = np.r_[1.0, a * np.ones(4), 1e-3 * b * np.ones(4)]
        else:
            x = rng.normal(size=n) * np.logspace(0, -3, n)
        y = x @ w_true + 1e-3 * rng.normal(size=3)
        w, P, _ = rls_update(w, P, x, y, lam, delta)
        if i % 97 == 0 or i == 29_999:
            vals = np.linalg.eigvalsh(P)
            min_eig, max_eig = min(min_eig, vals[0]), max(max_eig, vals[-1])
            asym = max(asym, float(np.max(np.abs(P - P.T))))
    assert min_eig > 0
    assert max_eig <= n * delta * (1 + 1e-9)  # trace(P) <= n delta
    assert asym == 0.0
    assert np.all(np.isfinite(w))
    np.linalg.cholesky(P)


def test_textbook_update_winds_up_where_the_bounded_one_does_not():
    """Without the bound, forgetting on unexciting regressors grows P by 1/lam per step (the reason for it)."""
    x = np.r_[1.0, np.zeros(3)]
    P_plain = 1.0 * np.eye(4)
    w, P = np.zeros((4, 1)), 1.0 * np.eye(4)
    for _ in range(200):
        k = P_plain @ x / (0.7 + x @ P_plain @ x)
        P_plain = (P_plain - np.outer(k, x @ P_plain)) / 0.7
        w, P, _ = rls_update(w, P, x, np.ones(1), 0.7, 1.0)
    assert P_plain[1, 1] == pytest.approx(0.7 ** -200)
    assert np.max(np.linalg.eigvalsh(P)) <= 1.0 + 1e-12
    assert w[0, 0] == pytest.approx(1.0)


@pytest.mark.parametrize("bad", [0.0, -0.1, 1.5, True, "0.9", float("nan")])
def test_forgetting_factor_out_of_range_is_named(bad):
    with pytest.raises(RLSError, match=r"lambda_rls must be a forgetting factor in \(0, 1\], got"):
        check_forgetting("lambda_rls", bad)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("inf")])
def test_initial_covariance_must_be_positive(bad):
    with pytest.raises(RLSError, match="initial_covariance must be a finite number > 0"):
        check_covariance(bad)
