"""Residual and consistent tangent of the coupled gel problem on a Q2/Q1 mesh (backward Euler).

Unknowns ``U``: the displacement of every node (``U[2 n + i]``, m) followed by
the chemical potential of every vertex (``U[2 n_nodes + v]``, J/mol).

Weak forms per unit thickness, over the reference (as-cured) body::

    R_u[a, i] = int P_iJ(F, mu) dN_a/dX_J dV - int b_i N_a dV
    R_mu[A]   = int (C(F) - C_prev) / dt M_A dV + int M_JK dmu/dX_K dM_A/dX_J dV

with the reference mobility ``M = D C / (R T) F^-1 F^-T`` (the pull-back of
``j = -(D c / R T) grad mu``, ``c = C / J``) and ``b`` the body force per
reference volume. Boundaries without prescribed ``mu`` are impermeable; those
with ``mu`` prescribed (the bath) exchange solvent freely. ``dt = inf`` gives
the steady problem (no storage term). The tangent is the exact derivative of
this residual (unsymmetric through the mobility and the coupling).

The sparsity pattern and the scatter from element matrices to it are built
once per mesh (:class:`Discretisation`); each assembly is then one
``np.bincount``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from fea import gel
from fea.elements import gauss_2d, geometry, q1_shape, q2_shape
from fea.mesh import Mesh

__all__ = ["Discretisation", "discretise", "assemble"]


@dataclass(frozen=True)
class Discretisation:
    """Precomputed quadrature data, dof maps and the sparsity pattern of one mesh."""

    mesh: Mesh
    layers: tuple
    N2: np.ndarray  # (q, 9)
    dN2: np.ndarray  # (e, q, 9, 2)
    N1: np.ndarray  # (q, 4)
    dN1: np.ndarray  # (e, q, 4, 2)
    dV: np.ndarray  # (e, q)
    u_dofs: np.ndarray  # (e, 18)
    mu_dofs: np.ndarray  # (e, 4)
    indptr: np.ndarray
    indices: np.ndarray
    scatter: np.ndarray  # (e * 22 * 22,) position of each element entry in the CSR data

    @property
    def n_dof(self) -> int:
        return self.mesh.n_dof

    @property
    def elem_dofs(self) -> np.ndarray:
        return np.concatenate([self.u_dofs, self.mu_dofs], axis=1)


def discretise(mesh: Mesh, layers, quadrature_order: int = 3) -> Discretisation:
    """Build the quadrature data and the fixed sparsity pattern.

    Parameters
    ----------
    mesh : Mesh
    layers : sequence of GelLayer
        Material of each ``mesh.layer`` tag.
    """
    layers = tuple(layers)
    if mesh.layer.max() >= len(layers):
        raise ValueError(f"mesh has layer tag {int(mesh.layer.max())} but only {len(layers)} materials were given")
    pts, w = gauss_2d(quadrature_order)
    N2, dN2_ref = q2_shape(pts)
    N1, dN1_ref = q1_shape(pts)
    coords = mesh.nodes[mesh.elements]
    dN2, dV = geometry(coords, dN2_ref, dN2_ref, w)
    dN1, _ = geometry(coords, dN2_ref, dN1_ref, w)
    u_dofs = (2 * mesh.elements[:, :, None] + np.arange(2)).reshape(len(mesh.elements), 18)
    mu_dofs = 2 * mesh.n_nodes + mesh.vertex_elements
    dofs = np.concatenate([u_dofs, mu_dofs], axis=1)
    rows = np.repeat(dofs, dofs.shape[1], axis=1).ravel()
    cols = np.tile(dofs, (1, dofs.shape[1])).ravel()
    key = rows.astype(np.int64) * mesh.n_dof + cols
    unique, scatter = np.unique(key, return_inverse=True)
    r, c = unique // mesh.n_dof, unique % mesh.n_dof
    indptr = np.concatenate([[0], np.cumsum(np.bincount(r, minlength=mesh.n_dof))])
    return Discretisation(mesh, layers, N2, dN2, N1, dN1, dV, u_dofs, mu_dofs, indptr, c, scatter)


def _inv(F):
    J = F[..., 0, 0] * F[..., 1, 1] - F[..., 0, 1] * F[..., 1, 0]
    inv = np.empty_like(F)
    inv[..., 0, 0], inv[..., 1, 1] = F[..., 1, 1], F[..., 0, 0]
    inv[..., 0, 1], inv[..., 1, 0] = -F[..., 0, 1], -F[..., 1, 0]
    return inv / J[..., None, None], J


def assemble(disc: Discretisation, U: np.ndarray, U_prev: np.ndarray, T_K: float, dt_s: float,
             body_force: np.ndarray = np.zeros(2), timings: dict | None = None) -> tuple[np.ndarray, sp.csr_matrix]:
    """Residual (n_dof,) and tangent (CSR) at ``U`` after a step ``dt_s`` from ``U_prev``.

    Parameters
    ----------
    U, U_prev : ndarray, shape (n_dof,)
    T_K : float
        Bath (and body) temperature at the end of the step, K.
    dt_s : float
        Step length in s; ``np.inf`` for the steady problem.
    body_force : ndarray, shape (2,)
        Force per reference volume, N/m^3.
    timings : dict, optional
        If given, receives ``element_s`` (material and element matrices) and
        ``scatter_s`` (residual and matrix scatter) for benchmarks.
    """
    start = time.perf_counter()
    m = disc.mesh
    e, q = disc.dV.shape
    u_e = U[disc.u_dofs].reshape(e, 9, 2)
    mu_e = U[disc.mu_dofs]
    mu_prev_e = U_prev[disc.mu_dofs]
    u_prev_e = U_prev[disc.u_dofs].reshape(e, 9, 2)
    F = np.eye(2) + np.einsum("eai,eqaJ->eqiJ", u_e, disc.dN2)
    F_prev = np.eye(2) + np.einsum("eai,eqaJ->eqiJ", u_prev_e, disc.dN2)
    mu = mu_e @ disc.N1.T  # (e, q)
    grad_mu = np.einsum("eA,eqAJ->eqJ", mu_e, disc.dN1)
    del mu_prev_e
    P = np.empty((e, q, 2, 2))
    A = np.empty((e, q, 2, 2, 2, 2))
    dP_dmu = np.empty((e, q, 2, 2))
    C = np.empty((e, q))
    C_prev = np.empty((e, q))
    mob = np.empty((e, q))  # D C / (R T)
    dmob_dJ = np.empty((e, q))
    for tag, layer in enumerate(disc.layers):
        sel = m.layer == tag
        if not sel.any():
            continue
        P[sel] = gel.first_piola(F[sel], mu[sel], T_K, layer)
        A[sel] = gel.stress_tangent(F[sel], mu[sel], T_K, layer)
        dP_dmu[sel] = gel.stress_mu_tangent(F[sel], layer)
        C[sel] = gel.solvent_content(F[sel], layer)
        C_prev[sel] = gel.solvent_content(F_prev[sel], layer)
        D = float(layer.diffusivity(T_K))
        mob[sel] = D * C[sel] / (gel.R_GAS * T_K)
        dmob_dJ[sel] = D / (gel.OMEGA * gel.R_GAS * T_K)
    Finv, J = _inv(F)
    B = np.einsum("eqJm,eqKm->eqJK", Finv, Finv)  # F^-1 F^-T
    Mref = mob[..., None, None] * B
    flux = np.einsum("eqJK,eqK->eqJ", Mref, grad_mu)  # minus the reference flux
    rate = 0.0 if np.isinf(dt_s) else 1.0 / dt_s
    dV = disc.dV
    # residuals
    R_u = np.einsum("eqiJ,eqaJ,eq->eai", P, disc.dN2, dV) - np.einsum("i,qa,eq->eai", body_force, disc.N2, dV)
    R_mu = np.einsum("eq,qA,eq->eA", rate * (C - C_prev), disc.N1, dV) + np.einsum("eqJ,eqAJ,eq->eA", flux,
                                                                                    disc.dN1, dV)
    R = np.bincount(disc.u_dofs.ravel(), weights=R_u.reshape(-1), minlength=m.n_dof)
    R += np.bincount(disc.mu_dofs.ravel(), weights=R_mu.ravel(), minlength=m.n_dof)
    # tangent blocks
    dNw = disc.dN2 * dV[..., None, None]
    K_uu = np.einsum("eqaJ,eqiJkL,eqbL->eaibk", dNw, A, disc.dN2).reshape(e, 18, 18)
    K_um = np.einsum("eqaJ,eqiJ,qB->eaiB", dNw, dP_dmu, disc.N1).reshape(e, 18, 4)
    dC_dF = -dP_dmu  # (J / Omega) F^-T
    # d(flux_J)/dF_kL = dmob/dJ J F^-T_kL B_JK g_K + mob dB_JK/dF_kL g_K,
    # dB_JK/dF_kL = -F^-1_Jk B_LK - B_JL F^-1_Kk
    Bg = np.einsum("eqJK,eqK->eqJ", B, grad_mu)
    Fg = np.einsum("eqKk,eqK->eqk", Finv, grad_mu)
    dflux = ((dmob_dJ * J)[..., None, None, None] * np.einsum("eqJ,eqkL->eqJkL", Bg, np.swapaxes(Finv, -1, -2))
             - mob[..., None, None, None] * (np.einsum("eqJk,eqL->eqJkL", Finv, Bg)
                                              + np.einsum("eqJL,eqk->eqJkL", B, Fg)))
    K_mu_u = (np.einsum("eq,qA,eqkL,eqbL->eAbk", rate * dV, disc.N1, dC_dF, disc.dN2)
              + np.einsum("eqAJ,eqJkL,eqbL,eq->eAbk", disc.dN1, dflux, disc.dN2, dV)).reshape(e, 4, 18)
    K_mm = np.einsum("eqAJ,eqJK,eqBK,eq->eAB", disc.dN1, Mref, disc.dN1, dV)
    Ke = np.empty((e, 22, 22))
    Ke[:, :18, :18], Ke[:, :18, 18:] = K_uu, K_um
    Ke[:, 18:, :18], Ke[:, 18:, 18:] = K_mu_u, K_mm
    mid = time.perf_counter()
    data = np.bincount(disc.scatter, weights=Ke.ravel(), minlength=len(disc.indices))
    K = sp.csr_matrix((data, disc.indices, disc.indptr), shape=(m.n_dof, m.n_dof))
    if timings is not None:
        timings["element_s"] = mid - start
        timings["scatter_s"] = time.perf_counter() - mid
    return R, K
