"""Full Newton with a backtracking line search, for one backward-Euler step or a steady state.

Convergence (all three scaled to be dimensionless):

* force residual  ``max |R_u| / (G_max L_ref)``     <= ``tol_residual``
* solvent residual ``max |R_mu| dt_ref / (C_ref L_ref^2)`` <= ``tol_residual``
  (``dt_ref`` is the step, or ``L_ref^2 / D_min`` for a steady solve)
* increment ``max |du| / L_ref`` and ``max |dmu| / (R T)`` <= ``tol_increment``

where ``L_ref`` is the smallest element size and ``C_ref = 1 / Omega``. The
linear system is solved with rows scaled by the residual scales and columns by
the increment scales (``L_ref`` and ``R T``), which makes it well conditioned. A step
is accepted if either test passes: Deuflhard's natural monotonicity test
(the simplified Newton correction at the trial point, i.e. the same
factorisation applied to the new residual, in the increment scales, is at
most ``(1 - step / 2)`` times the current correction), or a decrease of the
scaled residual's max-norm. Each test alone rejects good steps: after a
diffusion step the stiff mixing pressure makes the residual of a good full
step rise before it falls quadratically, and in the first iteration of a
free, bath-surrounded body the simplified correction can stay large while the
residual drops a hundredfold. A step that fails both (or leaves the
admissible set ``J > phi0``) is halved up to ``max_backtracks`` times.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from fea.fem import material as gel
from fea.fem.assembly import Discretisation, assemble
from fea.core.errors import ConvergenceError

__all__ = ["NewtonResult", "solve_step"]


class NewtonResult:
    """Converged state, the iteration history (scaled max-norm residuals) and the line-search steps."""

    def __init__(self, U: np.ndarray, history: list[float], iterations: int, steps: list[float]):
        self.U = U
        self.history = history
        self.iterations = iterations
        self.steps = steps


def _scales(disc: Discretisation, T_K: float, dt_s: float) -> tuple[np.ndarray, float]:
    m = disc.mesh
    sizes = np.sqrt(disc.dV.sum(1))
    L = float(sizes.min())
    G = max(layer.shear_modulus_Pa for layer in disc.layers)
    D = min(float(layer.diffusivity(T_K)) for layer in disc.layers)
    dt_ref = dt_s if np.isfinite(dt_s) else L**2 / D
    scale = np.empty(m.n_dof)
    scale[: 2 * m.n_nodes] = G * L
    scale[2 * m.n_nodes:] = L**2 / (gel.OMEGA * dt_ref)
    return scale, L


def solve_step(disc: Discretisation, U_guess: np.ndarray, U_prev: np.ndarray, T_K: float, dt_s: float,
               fixed: np.ndarray, body_force: np.ndarray = np.zeros(2), tol_residual: float = 1e-9,
               tol_increment: float = 1e-10, max_iterations: int = 25,
               max_backtracks: int = 8, solvent_source: np.ndarray | None = None) -> NewtonResult:
    """Solve ``R(U) = 0`` on the free dofs; ``U_guess[fixed]`` holds the prescribed values.

    Raises
    ------
    ConvergenceError
        With the temperature, the step and the residual history, if Newton fails.
    """
    m = disc.mesh
    U = U_guess.copy()
    fixed = np.asarray(fixed)
    free = np.setdiff1d(np.arange(m.n_dof), fixed)
    scale, L = _scales(disc, T_K, dt_s)
    inc_scale = np.where(np.arange(m.n_dof) < 2 * m.n_nodes, L, gel.R_GAS * T_K)
    history: list[float] = []
    steps: list[float] = []

    def norm(R):
        return float(np.abs(R[free] / scale[free]).max()) if free.size else 0.0


    R, K = assemble(disc, U, U_prev, T_K, dt_s, body_force, solvent_source=solvent_source)
    history.append(norm(R))
    for it in range(1, max_iterations + 1):
        # Solve the row- and column-scaled system: the raw one mixes moduli of 1e8 Pa with
        # mobilities of 1e-11 and loses all accuracy in the factorisation.
        rows, cols = 1.0 / scale[free], inc_scale[free]
        Kff = (sp.diags(rows) @ K[free][:, free] @ sp.diags(cols)).tocsc()
        try:
            lu = spla.splu(Kff, permc_spec="COLAMD")
            dU = -cols * lu.solve(rows * R[free])
        except RuntimeError as exc:
            raise ConvergenceError(f"singular tangent at T = {T_K:.2f} K, dt = {dt_s:g} s, iteration {it}: {exc}; "
                                   f"residual history {history}") from None
        step = 1.0
        size = float(np.linalg.norm(dU / inc_scale[free]))
        for _ in range(max_backtracks + 1):
            trial = U.copy()
            trial[free] += step * dU
            try:
                R_t, K_t = assemble(disc, trial, U_prev, T_K, dt_s, body_force, solvent_source=solvent_source)
                # natural monotonicity test: the simplified Newton correction must shrink
                simplified = float(np.linalg.norm(lu.solve(rows * R_t[free])))
                monotone = simplified <= (1.0 - 0.5 * step) * size
                if monotone or norm(R_t) < (1.0 - 1e-4 * step) * history[-1] or history[-1] < tol_residual:
                    break
            except ValueError:  # left the admissible set J > phi0
                pass
            step *= 0.5
        else:
            raise ConvergenceError(f"line search failed at T = {T_K:.2f} K, dt = {dt_s:g} s, iteration {it}; "
                                   f"residual history {history}")
        U, R, K = trial, R_t, K_t
        steps.append(step)
        history.append(norm(R))
        increment = float(np.abs(step * dU / inc_scale[free]).max())
        if history[-1] <= tol_residual and increment <= tol_increment:
            return NewtonResult(U, history, it, steps)
    raise ConvergenceError(f"Newton did not converge in {max_iterations} iterations at T = {T_K:.2f} K, "
                           f"dt = {dt_s:g} s; residual history {history}")
