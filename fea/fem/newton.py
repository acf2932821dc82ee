"""Newton's method with factorisation reuse and a backtracking line search, for one backward-Euler step.

Convergence (all three scaled to be dimensionless):

* force residual  ``max |R_u| / (G_max L_ref)``     <= ``tol_residual``
* solvent residual ``max |R_mu| dt_ref / (C_ref L_ref^2)`` <= ``tol_residual``
  (``dt_ref`` is the step, or ``L_ref^2 / D_min`` for a steady solve)
* increment ``max |du| / L_ref`` and ``max |dmu| / (R T)`` <= ``tol_increment``

Defaults 1e-8 and 1e-5 (0.25 nm on 25 um elements): on the nominal bilayer
cycle, tightening the increment test to 1e-7 changes the answers by 1e-8
relative and costs 15 % more iterations; loosening the residual test to 1e-6
changes the curvature by 0.3 %.

where ``L_ref`` is the smallest element size and ``C_ref = 1 / Omega``. The
linear system is solved with rows scaled by the residual scales and columns by
the increment scales (``L_ref`` and ``R T``), which makes it well conditioned
(raw condition number 1e18, scaled 1e7).

Factorisation reuse. The sparse LU of the scaled tangent
(:class:`fea.fem.pattern_lu.PatternLU`: a COLAMD column order and the pivots of
its last full factorisation kept for the pattern, so that a new tangent is
only refactorised numerically) is kept in a :class:`NewtonCache` across
iterations and steps and reused
(a chord, or simplified Newton, iteration: only the residual is assembled)
while it contracts: a chord correction is taken if it is at most
``reuse_contraction`` (0.5) times the previous correction and the scaled
residual at most doubles (Deuflhard's rule for simplified Newton; the
max-norm residual may rise while the corrections contract). Otherwise it is
discarded, and the tangent is assembled and refactorised at the current state
(a full Newton iteration with line search). A factorisation from a step of
another length is not reused if the step changed by more than a factor
``reuse_dt_ratio`` (3; the storage term scales with ``1 / dt``). Trial points
get the residual only; the tangent is assembled when a full iteration needs
it. On the nominal bilayer cycle these rules cut the factorisations from 231
to 194 and the tangent assemblies from 357 to about 250, with the same
curvature to 3e-8.

Globalisation (full Newton iterations). A step is accepted if either test
passes: Deuflhard's natural monotonicity test (the simplified Newton
correction at the trial point, in the increment scales, is at most
``(1 - step / 2)`` times the current correction), or a decrease of the scaled
residual's max-norm. Each test alone rejects good steps: after a diffusion
step the stiff mixing pressure makes the residual of a good full step rise
before it falls quadratically, and in the first iteration of a free,
bath-surrounded body the simplified correction can stay large while the
residual drops a hundredfold. A step that fails both (or leaves the
admissible set ``J > phi0``) is halved up to ``max_backtracks`` times.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fea.core.errors import ConvergenceError
from fea.fem import material as gel
from fea.fem.assembly import Discretisation, assemble

if TYPE_CHECKING:
    from fea.fem.pattern_lu import PatternLU  # deferred: ~0.25 s (scipy.sparse) (docs/design.md, section 10)

#: Threshold partial pivoting: keep the diagonal pivot if it is at least this fraction of the column's
#: largest entry. On the scaled tangent 0.01 (instead of 1, strict partial pivoting) cuts the fill by a
#: quarter and the factorisation time by 30 %, with solves accurate to 1e-8 relative and the same Newton
#: iterations on the nominal cycle (measured with SuperLU's ``diag_pivot_thresh``).
PIVOT_THRESHOLD = 0.01
#: fill-reducing column orders, as SuperLU names them (``scipy.sparse.linalg.splu``'s ``permc_spec``)
ORDERINGS = ("COLAMD", "MMD_AT_PLUS_A", "MMD_ATA", "NATURAL")

__all__ = ["NewtonResult", "NewtonCache", "solve_step", "residual_scales", "increment_scales"]


@dataclass(frozen=True)
class NewtonResult:
    """A converged Newton solve (a failure raises :class:`ConvergenceError` instead).

    Attributes
    ----------
    U : ndarray, shape (n_dof,)
        The converged state.
    history : list of float
        Scaled max-norm residual before the first and after every iteration.
    iterations : int
        Iterations taken (chord and full).
    steps : list of float
        Line-search step of every iteration (1 for chord iterations).
    factorisations : int
        LU factorisations made in this solve.
    success : bool
        Always True for a returned result (kept for SciPy-like result handling).
    message : str
    """

    U: np.ndarray
    history: list
    iterations: int
    steps: list
    factorisations: int = 0
    success: bool = True
    message: str = "converged"


class NewtonCache:
    """Linear-algebra state kept across Newton iterations and time steps.

    Holds the extraction of the free-dof block from the assembled CSR pattern
    (built once per set of prescribed dofs) and the last LU factorisation with
    the step length it was computed for. ``factorisations`` counts the LUs.
    ``ordering`` is the LU's fill-reducing column order (as SuperLU names
    them, :func:`fea.fem.pattern_lu.fill_reducing_order`): COLAMD by default.
    ``pattern_lu`` keeps the pivots of the block's last full factorisation.
    """

    def __init__(self, ordering: str = "COLAMD") -> None:
        if ordering not in ORDERINGS:
            raise ValueError(f"LU ordering {ordering!r}; expected one of {list(ORDERINGS)}")
        self.ordering = ordering
        self.factorisations = 0
        self._fixed_key: bytes | None = None
        self.lu = None
        self.lu_dt: float | None = None
        self.pattern_lu: PatternLU | None = None

    def block(self, disc: Discretisation, free: np.ndarray) -> tuple:
        """Positions in the CSR data of the free-free entries and the CSR pattern of that block."""
        key = free.tobytes()
        if key != self._fixed_key:
            n = disc.n_dof
            position = np.full(n, -1)
            position[free] = np.arange(free.size)
            rows = np.repeat(np.arange(n), np.diff(disc.indptr))
            keep = (position[rows] >= 0) & (position[disc.indices] >= 0)
            sub_rows, sub_cols = position[rows[keep]], position[disc.indices[keep]]
            indptr = np.concatenate([[0], np.cumsum(np.bincount(sub_rows, minlength=free.size))])
            self._block = (np.flatnonzero(keep), sub_rows, sub_cols, indptr)
            self._fixed_key = key
            self._layout = None
            self.lu = None
            from fea.fem.pattern_lu import PatternLU  # deferred: ~0.25 s (scipy.sparse) (docs/design.md, section 10)

            self.pattern_lu = PatternLU(self.ordering, PIVOT_THRESHOLD)
        return self._block

    def bordered_layout(self, block: tuple, n: int) -> tuple:
        """:func:`_bordered_layout` of the current block, built once."""
        if self._layout is None:
            self._layout = _bordered_layout(block, n)
        return self._layout


def residual_scales(disc: Discretisation, T_K: float, dt_s: float) -> tuple[np.ndarray, float]:
    """Residual scale of every dof and the reference length ``L_ref`` (m)."""
    sizes = np.sqrt(disc.dV.sum(1))
    L = float(sizes.min())
    G = max(layer.shear_modulus_Pa for layer in disc.layers)
    D = min(float(layer.diffusivity(T_K)) for layer in disc.layers)
    dt_ref = dt_s if np.isfinite(dt_s) else L**2 / D
    # displacements: force G L; potentials: solvent flow L^2 / (Omega dt); stretch: force G * area
    return np.array([G * L, L**2 / (gel.OMEGA * dt_ref), G * float(disc.dV.sum())])[disc.dofs.kind()], L


def increment_scales(disc: Discretisation, L: float, T_K: float) -> np.ndarray:
    """Natural size of a change of each unknown: ``L`` (m), ``R T`` (J/mol) and 1 (stretch)."""
    return np.array([L, gel.R_GAS * T_K, 1.0])[disc.dofs.kind()]


def _applied_force(disc: Discretisation, body_force: np.ndarray | None) -> np.ndarray:
    """Net dead load on the body, N per m of width: ``int b dV`` (shape (2,))."""
    if body_force is None:
        return np.zeros(2)
    b = np.asarray(body_force, dtype=float)
    return b * float(disc.dV.sum()) if b.ndim == 1 else np.einsum("eqi,eq->i", b, disc.dV)


def _bordered_layout(block: tuple, n: int) -> tuple:
    """Positions, within the free block's data, of its leading (n-1) x (n-1) block, last column, last row and corner."""
    _, sub_rows, sub_cols, _ = block
    inner = (sub_rows < n - 1) & (sub_cols < n - 1)
    inner_pos = np.flatnonzero(inner)
    indptr = np.concatenate([[0], np.cumsum(np.bincount(sub_rows[inner], minlength=n - 1))])
    col_pos = np.flatnonzero((sub_cols == n - 1) & (sub_rows < n - 1))
    row_pos = np.flatnonzero((sub_rows == n - 1) & (sub_cols < n - 1))
    corner = np.flatnonzero((sub_rows == n - 1) & (sub_cols == n - 1))
    return inner_pos, sub_cols[inner], indptr, col_pos, sub_rows[col_pos], row_pos, sub_cols[row_pos], corner


def _block_scales(block: tuple, layout: tuple | None, rows: np.ndarray, cols: np.ndarray) -> list[tuple]:
    """Positions in the tangent's CSR data and the products of their row and column scales, for the entries
    that :func:`_factorise` reads: the whole free block, or (with a bordered ``layout``) its inner block, last
    column, last row and corner. Built once per Newton solve (the scales depend on the step)."""
    keep, sub_rows, sub_cols, _ = block
    scale = rows[sub_rows] * cols[sub_cols]
    if layout is None:
        return [(keep, scale)]
    inner_pos, _, _, col_pos, _, row_pos, _, corner_pos = layout
    return [(keep[pos], scale[pos]) for pos in (inner_pos, col_pos, row_pos, corner_pos)]


def _factorise(K_data: np.ndarray, block: tuple, scales: list[tuple], layout: tuple | None, factoriser: PatternLU):
    """LU of the scaled free block; returns a solver of ``K_ff x = b`` in the scaled variables.

    With a bordered ``layout`` (:func:`_bordered_layout`), the last free unknown
    (the out-of-plane stretch, coupled to every other one) is eliminated by a
    Schur complement: its dense row and column would otherwise make the
    factorisation several times slower. The CSR arrays of a block read as CSC
    are its transpose: that is what is factorised, and solved transposed.
    ``factoriser`` keeps the pivots of the block's pattern between calls.
    ``K_data`` is the tangent's CSR data, ``scales`` is :func:`_block_scales`.
    """
    parts = [K_data[pos] * scale for pos, scale in scales]
    _, _, sub_cols, indptr = block
    n = indptr.size - 1
    if layout is None:
        lu = factoriser.factorise(indptr, sub_cols, parts[0])
        return lambda b: lu.solve(b, trans=True)
    _, inner_cols, inner_indptr, _, col_rows, _, row_cols, _ = layout
    inner, column, row, corner = parts
    lu = factoriser.factorise(inner_indptr, inner_cols, inner)
    border_col = np.zeros(n - 1)
    border_col[col_rows] = column
    border_row = np.zeros(n - 1)
    border_row[row_cols] = row
    y = lu.solve(border_col, trans=True)
    schur = float(corner.sum()) - border_row @ y

    def solve(b):
        x1 = lu.solve(b[:-1], trans=True)
        z = (b[-1] - border_row @ x1) / schur
        return np.concatenate([x1 - y * z, [z]])

    return solve


def solve_step(disc: Discretisation, U_guess: np.ndarray, U_prev: np.ndarray, T_K: float, dt_s: float,
               fixed: np.ndarray, body_force: np.ndarray | None = None, tol_residual: float = 1e-8,
               tol_increment: float = 1e-5, max_iterations: int = 25, max_backtracks: int = 8,
               solvent_source: np.ndarray | None = None, cache: NewtonCache | None = None,
               reuse_contraction: float = 0.5, reuse_dt_ratio: float = 3.0, kernels: tuple = (),
               ordering: str = "COLAMD") -> NewtonResult:
    """Solve ``R(U) = 0`` on the free dofs; ``U_guess[fixed]`` holds the prescribed values.

    Parameters
    ----------
    disc : Discretisation
    U_guess, U_prev : ndarray, shape (n_dof,)
        Starting point and the state at the start of the step.
    T_K : float
        Temperature at the end of the step, K.
    dt_s : float
        Step, s (``np.inf``: steady state).
    fixed : ndarray of int
        Prescribed dofs.
    cache : NewtonCache, optional
        Reuse factorisations across calls (chord iterations); without one,
        every iteration is a full Newton iteration.
    kernels : tuple of FormKernel
        Extra terms of the residual (e.g. :func:`fea.fem.contact.floor_kernel`).
    ordering : str
        LU column ordering when no ``cache`` is given (:data:`ORDERINGS`).

    Raises
    ------
    ConvergenceError
        With the temperature, the step and the residual history, if Newton fails.
    """
    U = U_guess.copy()
    free = np.setdiff1d(np.arange(disc.n_dof), np.asarray(fixed))
    chord = cache is not None
    cache = NewtonCache(ordering) if cache is None else cache
    block = cache.block(disc, free)
    bordered = disc.dofs.stretch is not None and free.size > 1 and free[-1] == disc.dofs.stretch
    layout = cache.bordered_layout(block, free.size) if bordered else None
    scale, L = residual_scales(disc, T_K, dt_s)
    inc_scale = increment_scales(disc, L, T_K)
    rows, cols = 1.0 / scale[free], inc_scale[free]
    scales = _block_scales(block, layout, rows, cols)
    history: list[float] = []
    steps: list[float] = []
    factorisations = 0

    def norm(R):
        return float(np.abs(R[free] / scale[free]).max()) if free.size else 0.0

    def residual(V, tangent):
        return assemble(disc, V, U_prev, T_K, dt_s, body_force, solvent_source=solvent_source, tangent=tangent,
                        kernels=kernels, csr=False)

    # kernels that hold the body's rigid modes (the floor) re-balance every iterate by a rigid shift, which
    # leaves the bulk residual unchanged (only when no displacement is prescribed); corrections are then
    # measured after the shift, so a near-singular rigid mode that the shift removes does not count
    balancers = [k.balance for k in kernels if hasattr(k, "balance")]
    if not balancers or np.any(np.asarray(fixed) < 2 * disc.mesh.n_nodes):
        balancers = []
    applied = _applied_force(disc, body_force) if balancers else None

    def correct(V, d):
        """``V + d`` on the free dofs, re-balanced, and the correction actually made."""
        trial = V.copy()
        trial[free] += d
        if not balancers:
            return trial, d
        for balance in balancers:
            trial = balance(trial, U_prev, dt_s, applied)
        return trial, (trial - V)[free]

    # a factorisation from a step of similar length may serve for chord iterations
    reusable = (cache.lu is not None and cache.lu_dt is not None and np.isfinite(dt_s) and np.isfinite(cache.lu_dt)
                and max(dt_s / cache.lu_dt, cache.lu_dt / dt_s) <= reuse_dt_ratio)
    solve = cache.lu if reusable else None
    try_chord = chord and solve is not None
    K = None  # the tangent at U, when already assembled
    U, _ = correct(U, 0.0)
    try:
        R, _ = residual(U, tangent=False)
    except ValueError:  # the predictor left the admissible set: start from the last state instead
        U = U_prev.copy()
        U[np.asarray(fixed)] = U_guess[np.asarray(fixed)]
        try:
            R, _ = residual(U, tangent=False)
        except ValueError as exc:
            raise ConvergenceError(f"inadmissible start at T = {T_K:.2f} K, dt = {dt_s:g} s: {exc}") from None
    history.append(norm(R))
    last_size = None  # size of the last correction, in the increment scales
    for it in range(1, max_iterations + 1):
        if try_chord:  # chord iteration with a factorisation from an earlier state
            trial, dU = correct(U, -cols * solve(rows * R[free]))
            size = float(np.abs(dU / cols).max())
            try:
                R_t, _ = residual(trial, tangent=False)
                r_t = norm(R_t)
                # Deuflhard's rule for simplified Newton: the corrections must contract; the
                # max-norm residual may rise a little on the way (the stiff mixing pressure)
                fast = r_t <= tol_residual or (r_t <= 2.0 * history[-1] and (
                    last_size is None or size <= reuse_contraction * last_size))
            except ValueError:  # left the admissible set J > phi0
                fast = False
            if fast:
                U, R, K, last_size = trial, R_t, None, size
                steps.append(1.0)
                history.append(r_t)
                if r_t <= tol_residual and size <= tol_increment:
                    return NewtonResult(U, history, it, steps, factorisations)
                continue
            try_chord = False  # too slow: full Newton from here on
        # full Newton iteration: tangent and factorisation at the current state
        if K is None:
            R, K = residual(U, tangent=True)
        try:
            solve = _factorise(K, block, scales, layout, cache.pattern_lu)
        except (RuntimeError, ArithmeticError) as exc:
            raise ConvergenceError(f"singular tangent at T = {T_K:.2f} K, dt = {dt_s:g} s, iteration {it}: {exc}; "
                                   f"residual history {history}") from None
        factorisations += 1
        cache.factorisations += 1
        cache.lu, cache.lu_dt = solve, dt_s
        dU = -cols * solve(rows * R[free])
        step = 1.0
        size = float(np.linalg.norm((correct(U, dU)[1] if balancers else dU) / cols))
        for _ in range(max_backtracks + 1):
            trial, made = correct(U, step * dU)
            try:
                R_t, _ = residual(trial, tangent=False)  # the tangent only if a full iteration follows
                # natural monotonicity test: the simplified Newton correction must shrink
                if balancers:
                    simplified = float(np.linalg.norm(correct(trial, -cols * solve(rows * R_t[free]))[1] / cols))
                else:
                    simplified = float(np.linalg.norm(solve(rows * R_t[free])))
                monotone = simplified <= (1.0 - 0.5 * step) * size
                if monotone or norm(R_t) < (1.0 - 1e-4 * step) * history[-1] or history[-1] < tol_residual:
                    break
            except ValueError:  # left the admissible set J > phi0
                pass
            step *= 0.5
        else:
            full = float(np.abs((correct(U, dU)[1] if balancers else dU) / cols).max())
            raise ConvergenceError(f"line search failed at T = {T_K:.2f} K, dt = {dt_s:g} s, iteration {it} "
                                   f"(Newton correction {full:.2e} of its scale); residual history {history}")
        U, R, K = trial, R_t, None
        steps.append(step)
        history.append(norm(R))
        last_size = float(np.abs((made if balancers else step * dU) / cols).max())
        if history[-1] <= tol_residual and last_size <= tol_increment:
            return NewtonResult(U, history, it, steps, factorisations)
        # in the fast (quadratic) phase the factorisation just made serves as a chord
        try_chord = chord and step == 1.0 and history[-1] <= 0.5 * history[-2]
    raise ConvergenceError(f"Newton did not converge in {max_iterations} iterations at T = {T_K:.2f} K, "
                           f"dt = {dt_s:g} s; residual history {history}; steps {steps} "
                           f"({factorisations} factorisations)")

