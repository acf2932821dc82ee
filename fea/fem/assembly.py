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
``np.bincount``. The strain-displacement matrices ``B`` are constant in the total
Lagrangian setting, so they are built once and every element block is a
batched ``B^T D B`` product (``@``), 3-5 times faster than ``einsum`` over the
fourth-order tangent (``benchmarks/bench_fea.py``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from fea.fem import material as gel
from fea.fem.elements import gauss_2d, geometry, q1_shape, q2_shape
from fea.fem.mesh import Mesh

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
    B: np.ndarray  # (e, q, 4, 18): vec(F - I) = B u_e, rows (iJ) = 00, 01, 10, 11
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
    B = np.zeros(dN2.shape[:2] + (2, 2, 9, 2))
    for i in range(2):
        B[:, :, i, :, :, i] = np.swapaxes(dN2, -1, -2)  # d(F_iJ)/d(u_ai) = dN_a/dX_J
    B = B.reshape(dN2.shape[:2] + (4, 18))
    u_dofs = (2 * mesh.elements[:, :, None] + np.arange(2)).reshape(len(mesh.elements), 18)
    mu_dofs = 2 * mesh.n_nodes + mesh.vertex_elements
    dofs = np.concatenate([u_dofs, mu_dofs], axis=1)
    rows = np.repeat(dofs, dofs.shape[1], axis=1).ravel()
    cols = np.tile(dofs, (1, dofs.shape[1])).ravel()
    key = rows.astype(np.int64) * mesh.n_dof + cols
    unique, scatter = np.unique(key, return_inverse=True)
    r, c = unique // mesh.n_dof, unique % mesh.n_dof
    indptr = np.concatenate([[0], np.cumsum(np.bincount(r, minlength=mesh.n_dof))])
    return Discretisation(mesh, layers, N2, dN2, N1, dN1, dV, B, u_dofs, mu_dofs, indptr, c, scatter)


def _inv(F):
    J = F[..., 0, 0] * F[..., 1, 1] - F[..., 0, 1] * F[..., 1, 0]
    inv = np.empty_like(F)
    inv[..., 0, 0], inv[..., 1, 1] = F[..., 1, 1], F[..., 0, 0]
    inv[..., 0, 1], inv[..., 1, 0] = -F[..., 0, 1], -F[..., 1, 0]
    return inv / J[..., None, None], J


def assemble(disc: Discretisation, U: np.ndarray, U_prev: np.ndarray, T_K: float, dt_s: float,
             body_force: np.ndarray = np.zeros(2), timings: dict | None = None,
             solvent_source: np.ndarray | None = None) -> tuple[np.ndarray, sp.csr_matrix]:
    """Residual (n_dof,) and tangent (CSR) at ``U`` after a step ``dt_s`` from ``U_prev``.

    Parameters
    ----------
    U, U_prev : ndarray, shape (n_dof,)
    T_K : float
        Bath (and body) temperature at the end of the step, K.
    dt_s : float
        Step length in s; ``np.inf`` for the steady problem.
    body_force : ndarray, shape (2,) or (e, q, 2)
        Force per reference volume, N/m^3: uniform, or at every quadrature point
        (for manufactured solutions). It does not depend on ``U`` (a dead load).
    solvent_source : ndarray, shape (e, q), optional
        Solvent supplied per reference volume and time at the quadrature points,
        mol/(m^3 s) (for manufactured solutions); independent of ``U``.
    timings : dict, optional
        If given, receives ``element_s`` (material and element matrices) and
        ``scatter_s`` (residual and matrix scatter) for benchmarks.
    """
    start = time.perf_counter()
    m = disc.mesh
    e, q = disc.dV.shape
    eye = np.eye(2)
    u_e = U[disc.u_dofs][:, None, :, None]  # (e, 1, 18, 1)
    F = eye + (disc.B @ u_e)[..., 0].reshape(e, q, 2, 2)
    F_prev = eye + (disc.B @ U_prev[disc.u_dofs][:, None, :, None])[..., 0].reshape(e, q, 2, 2)
    mu_e = U[disc.mu_dofs]
    mu = mu_e @ disc.N1.T  # (e, q)
    grad_mu = (mu_e[:, None, None, :] @ disc.dN1)[:, :, 0, :]  # (e, q, 2)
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
    B_cg = Finv @ np.swapaxes(Finv, -1, -2)  # F^-1 F^-T
    Mref = mob[..., None, None] * B_cg
    flux = (Mref @ grad_mu[..., None])[..., 0]  # minus the reference flux, (e, q, 2)
    rate = 0.0 if np.isinf(dt_s) else 1.0 / dt_s
    dV = disc.dV
    Bt = np.swapaxes(disc.B, -1, -2)  # (e, q, 18, 4)
    dNt = disc.dN1  # (e, q, 4, 2)
    # residuals
    b = np.broadcast_to(np.asarray(body_force, dtype=float), (e, q, 2))
    R_u = ((Bt @ P.reshape(e, q, 4, 1))[..., 0] * dV[..., None]).sum(1) \
        - np.einsum("eqi,qa,eq->eai", b, disc.N2, dV).reshape(e, 18)
    R_mu = (rate * (C - C_prev) * dV) @ disc.N1 + ((dNt @ flux[..., None])[..., 0] * dV[..., None]).sum(1)
    if solvent_source is not None:
        R_mu -= (np.asarray(solvent_source, dtype=float) * dV) @ disc.N1
    R = np.bincount(disc.u_dofs.ravel(), weights=R_u.ravel(), minlength=m.n_dof)
    R += np.bincount(disc.mu_dofs.ravel(), weights=R_mu.ravel(), minlength=m.n_dof)
    # tangent blocks as batched B^T D B products, summed over quadrature points
    w = dV[..., None, None]
    K_uu = (Bt @ (A.reshape(e, q, 4, 4) @ disc.B) * w).sum(1)
    K_um = (Bt @ (dP_dmu.reshape(e, q, 4, 1) * disc.N1[None, :, None, :]) * w).sum(1)
    dC_dF = -dP_dmu.reshape(e, q, 1, 4)  # (J / Omega) F^-T
    # d(flux_J)/dF_kL = dmob/dJ J F^-T_kL B_JK g_K + mob dB_JK/dF_kL g_K,
    # dB_JK/dF_kL = -F^-1_Jk B_LK - B_JL F^-1_Kk
    Bg = (B_cg @ grad_mu[..., None])[..., 0]
    Fg = (np.swapaxes(Finv, -1, -2) @ grad_mu[..., None])[..., 0]
    dflux = ((dmob_dJ * J)[..., None, None, None] * Bg[..., :, None, None] * np.swapaxes(Finv, -1, -2)[..., None, :, :]
             - mob[..., None, None, None] * (Finv[..., :, :, None] * Bg[..., None, None, :]
                                              + B_cg[..., :, None, :] * Fg[..., None, :, None])).reshape(e, q, 2, 4)
    K_mu_u = ((rate * disc.N1[None, :, :, None] * dC_dF + dNt @ dflux) @ disc.B * w).sum(1)
    K_mm = (dNt @ Mref @ np.swapaxes(dNt, -1, -2) * w).sum(1)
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
