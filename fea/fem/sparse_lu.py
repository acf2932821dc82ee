"""Sparse LU with a reusable pivot sequence: factorise once, refactorise new values on the same pattern.

Newton's tangents keep one sparsity pattern for a whole simulation, and most
of their factorisations repeat the same symbolic work. :func:`lu_factor` is a
left-looking (Gilbert-Peierls) LU with threshold partial pivoting on a given
column order; :func:`lu_refactor` recomputes the numbers of L and U for new
matrix values on the same pattern with the same pivots, with no graph search,
and reports a pivot that has become too small (the caller then factorises
afresh). The algorithm is the classical one (Gilbert and Peierls 1988, as in
Davis, *Direct Methods for Sparse Linear Systems*, 2006, ch. 6); the
refactorisation is what KLU calls ``klu_refactor``.

With ``P A Q = L U`` (``P`` from the pivots, ``Q`` the column order), L is
unit lower triangular and U upper triangular, both stored by columns with row
indices in pivot order: L's diagonal comes first in each column, U's last.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

__all__ = ["LUFactors", "SingularMatrixError", "lu_factor", "lu_refactor", "lu_solve", "SuperLUFactors"]


class SingularMatrixError(ArithmeticError):
    """A column had no usable pivot: the matrix is (structurally or numerically) singular."""


@dataclass
class LUFactors:
    """L and U (CSC, rows in pivot order), the row pivots and the column order of ``P A Q = L U``.

    ``pinv[i]`` is the pivot position of original row ``i``; ``q[k]`` is the
    original column factorised in position ``k``. ``n_pattern`` is the number
    of stored entries of the matrix that was factorised (a refactorisation must
    have the same pattern).
    """

    Lp: np.ndarray
    Li: np.ndarray
    Lx: np.ndarray
    Up: np.ndarray
    Ui: np.ndarray
    Ux: np.ndarray
    pinv: np.ndarray
    q: np.ndarray
    n_pattern: int
    Ap: np.ndarray | None = None  # the matrix's column pointers and its row indices in pivot order,
    Ai_pivot: np.ndarray | None = None  # for refactorisations

    @property
    def n(self) -> int:
        return self.q.size

    @property
    def nnz(self) -> int:
        """Stored entries of L and U together (L's unit diagonal included)."""
        return int(self.Lp[-1] + self.Up[-1])

    def solve(self, b: np.ndarray, trans: bool = False) -> np.ndarray:
        """:func:`lu_solve` with these factors."""
        return lu_solve(self, b, trans)


class SuperLUFactors:
    """SciPy's SuperLU object behind the same ``solve(b, trans)`` as :class:`LUFactors`."""

    def __init__(self, lu) -> None:
        self.lu = lu

    def solve(self, b: np.ndarray, trans: bool = False) -> np.ndarray:
        return self.lu.solve(np.asarray(b, dtype=float), trans="T" if trans else "N")


@njit(cache=True)
def _reach(Lp, Li, pinv, Ap, Ai, col, xi, stack, pstack, mark, stamp):
    """Rows reachable from column ``col`` of A in the graph of L, in topological order in ``xi[top:]``."""
    n = pinv.size
    top = n
    for p0 in range(Ap[col], Ap[col + 1]):
        start = Ai[p0]
        if mark[start] == stamp:
            continue
        head = 0
        stack[0] = start
        while head >= 0:
            j = stack[head]
            jnew = pinv[j]
            if mark[j] != stamp:
                mark[j] = stamp
                pstack[head] = Lp[jnew] if jnew >= 0 else 0
            end = Lp[jnew + 1] if jnew >= 0 else 0
            descended = False
            for p in range(pstack[head], end):
                i = Li[p]
                if mark[i] == stamp:
                    continue
                pstack[head] = p + 1
                head += 1
                stack[head] = i
                descended = True
                break
            if not descended:
                head -= 1
                top -= 1
                xi[top] = j
    return top


@njit(cache=True)
def _grow(a, size):
    out = np.empty(max(size, 2 * a.size), a.dtype)
    out[:a.size] = a
    return out


@njit(cache=True)
def _factor(Ap, Ai, Ax, q, tol):
    n = q.size
    cap = 4 * Ai.size + n
    Lp = np.zeros(n + 1, np.int64)
    Up = np.zeros(n + 1, np.int64)
    Li = np.empty(cap, np.int64)
    Lx = np.empty(cap)
    Ui = np.empty(cap, np.int64)
    Ux = np.empty(cap)
    pinv = np.full(n, -1, np.int64)
    x = np.zeros(n)
    xi = np.empty(n, np.int64)
    stack = np.empty(n, np.int64)
    pstack = np.empty(n, np.int64)
    mark = np.full(n, -1, np.int64)
    lnz = 0
    unz = 0
    for k in range(n):
        Lp[k] = lnz
        Up[k] = unz
        if lnz + n > Li.size:
            Li = _grow(Li, lnz + n)
            Lx = _grow(Lx, lnz + n)
        if unz + n > Ui.size:
            Ui = _grow(Ui, unz + n)
            Ux = _grow(Ux, unz + n)
        col = q[k]
        top = _reach(Lp, Li, pinv, Ap, Ai, col, xi, stack, pstack, mark, k)
        for p in range(Ap[col], Ap[col + 1]):
            x[Ai[p]] += Ax[p]
        for px in range(top, n):  # x = L \ A(:, col) on the reach
            j = xi[px]
            J = pinv[j]
            if J < 0:
                continue
            xj = x[j]
            for p in range(Lp[J] + 1, Lp[J + 1]):
                x[Li[p]] -= Lx[p] * xj
        ipiv = -1
        amax = -1.0
        for px in range(top, n):
            i = xi[px]
            if pinv[i] < 0:
                t = abs(x[i])
                if t > amax:
                    amax = t
                    ipiv = i
            else:
                Ui[unz] = pinv[i]
                Ux[unz] = x[i]
                unz += 1
        if ipiv < 0 or amax <= 0.0:
            return k, Lp, Li, Lx, Up, Ui, Ux, pinv
        if pinv[col] < 0 and mark[col] == k and abs(x[col]) >= tol * amax:
            ipiv = col  # the diagonal, when it is large enough: less fill
        pivot = x[ipiv]
        Ui[unz] = k
        Ux[unz] = pivot
        unz += 1
        pinv[ipiv] = k
        Li[lnz] = ipiv
        Lx[lnz] = 1.0
        lnz += 1
        for px in range(top, n):
            i = xi[px]
            if pinv[i] < 0:
                Li[lnz] = i
                Lx[lnz] = x[i] / pivot
                lnz += 1
            x[i] = 0.0
    Lp[n] = lnz
    Up[n] = unz
    for p in range(lnz):
        Li[p] = pinv[Li[p]]
    return -1, Lp, Li[:lnz].copy(), Lx[:lnz].copy(), Up, Ui[:unz].copy(), Ux[:unz].copy(), pinv


@njit(cache=True)
def _refactor(Ap, Ai_pivot, Ax, Lp, Li, Lx, Up, Ui, Ux, q, tol):
    n = q.size
    x = np.zeros(n)
    for k in range(n):
        col = q[k]
        for p in range(Ap[col], Ap[col + 1]):
            x[Ai_pivot[p]] += Ax[p]
        for p in range(Up[k], Up[k + 1] - 1):  # U's column in topological order, the diagonal last
            J = Ui[p]
            xj = x[J]
            Ux[p] = xj
            x[J] = 0.0
            for pp in range(Lp[J] + 1, Lp[J + 1]):
                x[Li[pp]] -= Lx[pp] * xj
        pivot = x[k]
        x[k] = 0.0
        amax = abs(pivot)
        for pp in range(Lp[k] + 1, Lp[k + 1]):
            amax = max(amax, abs(x[Li[pp]]))
        if pivot == 0.0 or abs(pivot) < tol * amax:
            return k
        Ux[Up[k + 1] - 1] = pivot
        for pp in range(Lp[k] + 1, Lp[k + 1]):
            i = Li[pp]
            Lx[pp] = x[i] / pivot
            x[i] = 0.0
    return -1


@njit(cache=True)
def _solve(Lp, Li, Lx, Up, Ui, Ux, pinv, q, b):
    n = q.size
    y = np.empty(n)
    for i in range(n):
        y[pinv[i]] = b[i]
    for k in range(n):
        yk = y[k]
        for p in range(Lp[k] + 1, Lp[k + 1]):
            y[Li[p]] -= Lx[p] * yk
    for k in range(n - 1, -1, -1):
        yk = y[k] / Ux[Up[k + 1] - 1]
        y[k] = yk
        for p in range(Up[k], Up[k + 1] - 1):
            y[Ui[p]] -= Ux[p] * yk
    x = np.empty(n)
    for k in range(n):
        x[q[k]] = y[k]
    return x


@njit(cache=True)
def _solve_transposed(Lp, Li, Lx, Up, Ui, Ux, pinv, q, b):
    n = q.size
    w = np.empty(n)
    for k in range(n):  # U^T w = b[q]
        s = b[q[k]]
        for p in range(Up[k], Up[k + 1] - 1):
            s -= Ux[p] * w[Ui[p]]
        w[k] = s / Ux[Up[k + 1] - 1]
    for k in range(n - 1, -1, -1):  # L^T v = w, in place
        s = w[k]
        for p in range(Lp[k] + 1, Lp[k + 1]):
            s -= Lx[p] * w[Li[p]]
        w[k] = s
    x = np.empty(n)
    for i in range(n):
        x[i] = w[pinv[i]]
    return x


def _csc_arrays(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray) -> tuple:
    return (np.ascontiguousarray(indptr, dtype=np.int64), np.ascontiguousarray(indices, dtype=np.int64),
            np.ascontiguousarray(data, dtype=float))


def lu_factor(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray, column_order: np.ndarray | None = None,
              pivot_threshold: float = 1.0) -> LUFactors:
    """LU of an n x n CSC matrix with threshold partial pivoting.

    Parameters
    ----------
    indptr, indices, data : ndarray, shapes (n + 1,), (nnz,), (nnz,)
        The matrix in compressed sparse columns (duplicates are summed).
    column_order : ndarray of int, shape (n,), optional
        The columns in the order they are eliminated (a fill-reducing order);
        the natural order when omitted.
    pivot_threshold : float
        Keep the diagonal entry as pivot if it is at least this fraction of
        the largest candidate in its column (1: strict partial pivoting).

    Raises
    ------
    SingularMatrixError
        If a column has no nonzero pivot candidate.
    """
    Ap, Ai, Ax = _csc_arrays(indptr, indices, data)
    n = Ap.size - 1
    q = np.arange(n, dtype=np.int64) if column_order is None else np.asarray(column_order, dtype=np.int64)
    if q.shape != (n,) or not np.array_equal(np.sort(q), np.arange(n)):
        raise ValueError(f"column_order must be a permutation of 0..{n - 1}; got shape {q.shape}")
    if not 0.0 < pivot_threshold <= 1.0:
        raise ValueError(f"pivot_threshold {pivot_threshold!r}; expected a value in (0, 1]")
    failed, Lp, Li, Lx, Up, Ui, Ux, pinv = _factor(Ap, Ai, Ax, q, float(pivot_threshold))
    if failed >= 0:
        raise SingularMatrixError(f"no nonzero pivot in column {int(q[failed])} (elimination step {failed} of {n})")
    # unsigned indices: numba then skips the negative-index check in the inner loops (2x faster)
    index = np.uint32 if max(Lp[-1], Up[-1], Ai.size) < 2**32 else np.uint64
    return LUFactors(*(a.astype(index) for a in (Lp, Li)), Lx, *(a.astype(index) for a in (Up, Ui)), Ux,
                     pinv.astype(index), q.astype(index), int(Ai.size), Ap.astype(index), pinv[Ai].astype(index))


def lu_refactor(factors: LUFactors, data: np.ndarray, indptr: np.ndarray, indices: np.ndarray,
                pivot_threshold: float = 0.001) -> LUFactors | None:
    """New values on the pattern of ``factors``, with its pivots; None if a pivot became too small.

    ``indptr`` and ``indices`` must be the pattern that ``factors`` was
    computed from. A pivot below ``pivot_threshold`` times its column's
    largest entry would make the factors inaccurate: then None is returned and
    the caller should factorise afresh with :func:`lu_factor`.
    """
    if len(indices) != factors.n_pattern or len(indptr) != factors.n + 1 or len(data) != factors.n_pattern:
        raise ValueError(f"pattern of {len(indptr) - 1} columns and {len(indices)} entries ({len(data)} values); "
                         f"the factors were made for {factors.n} and {factors.n_pattern}")
    Lx, Ux = np.empty_like(factors.Lx), np.empty_like(factors.Ux)
    Lx[factors.Lp[:-1]] = 1.0
    failed = _refactor(factors.Ap, factors.Ai_pivot, np.ascontiguousarray(data, dtype=float), factors.Lp, factors.Li,
                       Lx, factors.Up, factors.Ui, Ux, factors.q, float(pivot_threshold))
    if failed >= 0:
        return None
    return LUFactors(factors.Lp, factors.Li, Lx, factors.Up, factors.Ui, Ux, factors.pinv, factors.q,
                     factors.n_pattern, factors.Ap, factors.Ai_pivot)


def lu_solve(factors: LUFactors, b: np.ndarray, trans: bool = False) -> np.ndarray:
    """Solve ``A x = b`` (or ``A^T x = b`` with ``trans``) with the factors of A; b of shape (n,)."""
    b = np.ascontiguousarray(b, dtype=float)
    if b.shape != (factors.n,):
        raise ValueError(f"right-hand side of shape {b.shape}; expected ({factors.n},)")
    f = factors
    solver = _solve_transposed if trans else _solve
    return solver(f.Lp, f.Li, f.Lx, f.Up, f.Ui, f.Ux, f.pinv, f.q, b)
