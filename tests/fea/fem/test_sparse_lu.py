"""The sparse LU with reusable pivots: factors that reproduce the matrix, solves against dense LAPACK, refactorisation."""

import numpy as np
import pytest
import scipy.sparse as sp

from fea.fem.pattern_lu import PatternLU
from fea.fem.sparse_lu import SingularMatrixError, lu_factor, lu_refactor, lu_solve


def _random_matrix(n: int, density: float, seed: int, weak_diagonal: bool = True) -> sp.csc_matrix:
    """A nonsymmetric sparse matrix; a weak diagonal forces off-diagonal pivots."""
    rng = np.random.default_rng(seed)
    A = sp.random(n, n, density=density, random_state=rng, format="csc")
    A.data = rng.standard_normal(A.data.size)
    diag = (1e-3 if weak_diagonal else 10.0) * rng.standard_normal(n)
    A = (A + sp.diags(diag) + sp.eye(n, k=1)).tocsc()  # the superdiagonal keeps it nonsingular in practice
    A.sort_indices()
    return A


def _dense(f, part: str) -> np.ndarray:
    n = f.n
    if part == "L":
        return sp.csc_matrix((f.Lx, f.Li.astype(np.int64), f.Lp.astype(np.int64)), shape=(n, n)).toarray()
    return sp.csc_matrix((f.Ux, f.Ui.astype(np.int64), f.Up.astype(np.int64)), shape=(n, n)).toarray()


@pytest.mark.parametrize("threshold", [1.0, 0.01])
def test_factors_reproduce_the_permuted_matrix(threshold):
    A = _random_matrix(60, 0.08, seed=1)
    order = np.random.default_rng(2).permutation(60)
    f = lu_factor(A.indptr, A.indices, A.data, order, threshold)
    L, U = _dense(f, "L"), _dense(f, "U")
    assert np.allclose(np.diag(L), 1.0) and np.allclose(np.triu(L, 1), 0.0) and np.allclose(np.tril(U, -1), 0.0)
    PAQ = np.empty((60, 60))
    PAQ[f.pinv.astype(np.int64)] = A.toarray()  # row i of A goes to position pinv[i]
    PAQ = PAQ[:, f.q.astype(np.int64)]
    assert np.abs(L @ U - PAQ).max() <= 1e-12 * np.abs(A.data).max() * 60
    if threshold == 1.0:  # strict partial pivoting: every multiplier at most 1 in size
        assert np.abs(f.Lx).max() <= 1.0 + 1e-14


@pytest.mark.parametrize("trans", [False, True])
def test_solves_agree_with_dense_lapack(trans):
    A = _random_matrix(200, 0.03, seed=3)
    b = np.random.default_rng(4).standard_normal(200)
    f = lu_factor(A.indptr, A.indices, A.data, np.random.default_rng(5).permutation(200), 0.01)
    dense = A.toarray().T if trans else A.toarray()
    expected = np.linalg.solve(dense, b)
    assert np.allclose(lu_solve(f, b, trans=trans), expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())


def test_refactorisation_solves_new_values_with_the_old_pivots():
    A = _random_matrix(150, 0.04, seed=6, weak_diagonal=False)
    f = lu_factor(A.indptr, A.indices, A.data, None, 0.01)
    B = A.copy()
    B.data = B.data * (1.0 + 0.1 * np.random.default_rng(7).standard_normal(B.data.size))
    g = lu_refactor(f, B.data, B.indptr, B.indices)
    assert g is not None and np.array_equal(g.pinv, f.pinv)
    b = np.ones(150)
    assert np.allclose(lu_solve(g, b, trans=True), np.linalg.solve(B.toarray().T, b), rtol=1e-9, atol=1e-12)
    # the factors of the first matrix are unchanged
    assert np.allclose(lu_solve(f, b), np.linalg.solve(A.toarray(), b), rtol=1e-9, atol=1e-12)


def test_refactorisation_refuses_a_collapsed_pivot_and_pattern_lu_factorises_afresh():
    A = sp.csc_matrix(np.array([[1.0, 1.0], [1.0, 3.0]]))
    f = lu_factor(A.indptr, A.indices, A.data)
    assert f.pinv.tolist() == [0, 1]  # the diagonal pivot
    B = sp.csc_matrix(np.array([[1e-9, 1.0], [1.0, 3.0]]))  # same pattern; that pivot is now tiny
    assert lu_refactor(f, B.data, B.indptr, B.indices, pivot_threshold=1e-4) is None
    lu = PatternLU("NATURAL", pivot_threshold=1.0)
    lu.factorise(A.indptr, A.indices, A.data)
    lu.factorise(A.indptr, A.indices, 2.0 * A.data)
    g = lu.factorise(B.indptr, B.indices, B.data)
    assert (lu.full, lu.refactored) == (2, 1)
    assert g.pinv.tolist() == [1, 0]  # row 1 pivots first now
    assert np.allclose(lu_solve(g, np.array([1.0, 2.0])), np.linalg.solve(B.toarray(), [1.0, 2.0]))


def test_singular_and_mismatched_inputs_are_named():
    A = sp.csc_matrix(np.array([[1.0, 0.0, 2.0], [0.0, 0.0, 0.0], [3.0, 0.0, 4.0]]))
    A.eliminate_zeros()
    with pytest.raises(SingularMatrixError, match="no nonzero pivot in column 1"):
        lu_factor(A.indptr, A.indices, A.data)
    B = sp.csc_matrix(np.eye(3))
    with pytest.raises(ValueError, match="permutation of 0..2"):
        lu_factor(B.indptr, B.indices, B.data, np.array([0, 0, 1]))
    with pytest.raises(ValueError, match=r"pivot_threshold 0.0; expected a value in \(0, 1\]"):
        lu_factor(B.indptr, B.indices, B.data, None, 0.0)
    f = lu_factor(B.indptr, B.indices, B.data)
    C = sp.csc_matrix(np.ones((3, 3)))
    with pytest.raises(ValueError, match=r"9 entries \(9 values\); the factors were made for 3 and 3"):
        lu_refactor(f, C.data, C.indptr, C.indices)
    with pytest.raises(ValueError, match=r"right-hand side of shape \(2,\); expected \(3,\)"):
        lu_solve(f, np.ones(2))


@pytest.mark.parametrize("max_size", [10, 1000])
def test_pattern_lu_solves_with_superlu_above_its_size_and_with_its_own_lu_below(max_size):
    A = _random_matrix(80, 0.05, seed=8)
    lu = PatternLU("COLAMD", max_size=max_size)
    b = np.random.default_rng(9).standard_normal(80)
    for scale in (1.0, 3.0):  # the second call refactorises (own LU) or factorises again (SuperLU)
        factors = lu.factorise(A.indptr, A.indices, scale * A.data)
        for trans in (False, True):
            dense = scale * (A.toarray().T if trans else A.toarray())
            assert np.allclose(factors.solve(b, trans), np.linalg.solve(dense, b), rtol=1e-8, atol=1e-10)
    assert (lu.full, lu.refactored) == ((2, 0) if max_size == 10 else (1, 1))
