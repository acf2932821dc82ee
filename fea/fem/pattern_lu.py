"""Factorisations of one sparsity pattern: a fill-reducing column order, then numerical refactorisations.

:class:`PatternLU` keeps the pivots of the last full factorisation (:func:`fea.fem.sparse_lu.lu_factor`) and
refactorises later matrices of the same pattern in place (:func:`fea.fem.sparse_lu.lu_refactor`), falling back to a
full factorisation when a pivot degrades or above :data:`MAX_REFACTOR_SIZE` unknowns.
"""

from __future__ import annotations

import numpy as np

from fea.fem.sparse_lu import LUFactors, SuperLUFactors, lu_factor, lu_refactor

__all__ = ["fill_reducing_order", "MAX_REFACTOR_SIZE", "PatternLU"]


def fill_reducing_order(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray,
                        ordering: str = "MMD_AT_PLUS_A") -> np.ndarray:
    """SuperLU's fill-reducing column order of a CSC matrix (``permc_spec`` of ``scipy.sparse.linalg.splu``).

    The order depends on the pattern only; it is read off one SuperLU
    factorisation. Returns the columns in elimination order, shape (n,).
    """
    import scipy.sparse as sp  # deferred: ~0.25 s (docs/design.md, section 10)
    import scipy.sparse.linalg as spla  # deferred: ~0.5 s (docs/design.md, section 10)

    n = len(indptr) - 1
    lu = spla.splu(sp.csc_matrix((data, indices, indptr), shape=(n, n)), permc_spec=ordering)
    return np.argsort(lu.perm_c)


#: Above this many unknowns SuperLU's supernodal factorisation beats the refactorisation (benchmarks/perf/bench_fea.py:
#: 1.3-2x slower than the refactorisation up to about 3,000 unknowns, 1.2x faster at 12,000)
MAX_REFACTOR_SIZE = 6000


class PatternLU:
    """Factorises matrices of one sparsity pattern, reusing the pivots of the last full factorisation.

    The first call computes a fill-reducing column order (:func:`fill_reducing_order`)
    and a full factorisation with threshold pivoting; later calls
    refactorise with those pivots (:func:`lu_refactor`) and factorise afresh
    only when a pivot falls below ``refactor_threshold`` of its column. The
    result depends on the sequence of matrices since the last full
    factorisation: keep one instance per sequence that must be reproducible
    (e.g. per cycle between checkpoints). ``full`` and ``refactored`` count
    the two kinds of factorisation. Matrices larger than ``max_size`` go to
    SuperLU (``scipy.sparse.linalg.splu``, the same order and threshold)
    every time, which is faster there.
    """

    def __init__(self, ordering: str = "COLAMD", pivot_threshold: float = 0.01,
                 refactor_threshold: float = 1e-4, max_size: int = MAX_REFACTOR_SIZE) -> None:
        self.ordering = ordering
        self.pivot_threshold = pivot_threshold
        self.refactor_threshold = refactor_threshold
        self.max_size = max_size
        self.full = 0
        self.refactored = 0
        self._order: np.ndarray | None = None
        self._factors: LUFactors | None = None

    def factorise(self, indptr: np.ndarray, indices: np.ndarray, data: np.ndarray) -> LUFactors | SuperLUFactors:
        """Factors of the CSC matrix ``(data, indices, indptr)``; the pattern must not change between calls.

        The result's ``solve(b, trans=False)`` solves with the matrix (or its transpose).
        """
        if len(indptr) - 1 > self.max_size:
            import scipy.sparse as sp  # deferred: ~0.25 s (docs/design.md, section 10)
            import scipy.sparse.linalg as spla  # deferred: ~0.5 s (docs/design.md, section 10)

            n = len(indptr) - 1
            self.full += 1
            return SuperLUFactors(spla.splu(sp.csc_matrix((data, indices, indptr), shape=(n, n)),
                                             permc_spec=self.ordering, diag_pivot_thresh=self.pivot_threshold))
        if self._factors is not None:
            factors = lu_refactor(self._factors, data, indptr, indices, self.refactor_threshold)
            if factors is not None:
                self.refactored += 1
                self._factors = factors
                return factors
        if self._order is None:
            self._order = fill_reducing_order(indptr, indices, data, self.ordering)
        self._factors = lu_factor(indptr, indices, data, self._order, self.pivot_threshold)
        self.full += 1
        return self._factors
