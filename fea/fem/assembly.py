"""Residual and consistent tangent of the coupled gel problem on a Q2/Q1 mesh (backward Euler).

Unknowns ``U`` (:class:`DofMap`): the displacement of every node
(``U[2 n + i]``, m), then the chemical potential of every vertex
(``U[2 n_nodes + v]``, J/mol), then, in generalised plane strain, one global
unknown: the uniform out-of-plane stretch minus one (``U[-1]``). Its
equation is zero net out-of-plane force, ``int P_33 dV = 0``: a long strip
free in its width direction. In plane strain the stretch is 1 and there is
no such unknown.

Weak forms per unit thickness, over the reference (as-cured) body::

    R_u[a, i] = int P_iJ(F, mu) dN_a/dX_J dV - int b_i N_a dV
    R_z       = int P_33 dV                            (generalised plane strain)
    R_mu[A]   = int (C(F) - C_prev) / dt M_A dV + int M_JK dmu/dX_K dM_A/dX_J dV - int s M_A dV

with the reference mobility ``M = D C / (R T) F^-1 F^-T`` (the pull-back of
``j = -(D c / R T) grad mu``, ``c = C / J``) and ``b`` the body force per
reference volume, ``s`` a solvent source (manufactured solutions only). Boundaries without prescribed ``mu`` are impermeable; those
with ``mu`` prescribed (the bath) exchange solvent freely. ``dt = inf`` gives
the steady problem (no storage term). The tangent is the exact derivative of
this residual (unsymmetric through the mobility and the coupling).

``assemble`` sums form kernels, each returning element residuals and matrices
in the layout of ``Discretisation.elem_dofs``: the gel's bulk terms
(:func:`gel_kernel`), the dead load, a solvent source and any extra kernel
(contact, later). The sparsity pattern and the scatter from element matrices to it are built
once per mesh (:class:`Discretisation`); each assembly is then one
``np.bincount``. The strain-displacement matrices ``B`` are constant in the total
Lagrangian setting, so they are built once and every element block is a
batched ``B^T D B`` product (``@``), 3-5 times faster than ``einsum`` over the
fourth-order tangent (``benchmarks/perf/bench_fea.py``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from functools import cached_property
from typing import Callable

import numpy as np

from fea.fem import material as gel
from fea.fem.elements import DofMap, gauss_2d, geometry, inverse_2x2, q1_shape, q2_shape
from fea.fem.mesh import Mesh

__all__ = ["KINEMATICS", "MIXING", "DofMap", "Discretisation", "discretise", "assemble", "gel_kernel", "body_force_kernel",
           "solvent_source_kernel", "FormKernel", "inverse_2x2", "deformation_gradient"]

KINEMATICS = ("generalised_plane_strain", "plane_strain")
MIXING = ("pointwise", "projected")


@dataclass(frozen=True)
class Discretisation:
    """Precomputed quadrature data, dof map and the sparsity pattern of one mesh."""

    mesh: Mesh
    layers: tuple
    kinematics: str
    dofs: DofMap
    N2: np.ndarray  # (q, 9)
    dN2: np.ndarray  # (e, q, 9, 2)
    N1: np.ndarray  # (q, 4)
    dN1: np.ndarray  # (e, q, 4, 2)
    dV: np.ndarray  # (e, q)
    B: np.ndarray  # (e, q, 4, 18): vec(F - I) = B u_e, rows (iJ) = 00, 01, 10, 11
    u_dofs: np.ndarray  # (e, 18)
    mu_dofs: np.ndarray  # (e, 4)
    mixing: str  # "pointwise" or "projected" (see discretise)
    layer_elements: tuple  # element indices of each layer tag
    M1_inv: np.ndarray  # (e, m, m) inverse of each element's mass matrix of the projection basis
    P_basis: np.ndarray  # (e, q, m) projection basis at the quadrature points (Q1)
    indptr: np.ndarray
    indices: np.ndarray
    scatter: np.ndarray  # position of each element-matrix entry in the CSR data

    @property
    def n_dof(self) -> int:
        return self.dofs.n_dof

    @cached_property
    def memo(self) -> dict:
        """Values computed from this discretisation and a few scalars, kept between assemblies (dead loads,
        the material table of the last temperature)."""
        return {}

    @cached_property
    def elem_dofs(self) -> np.ndarray:
        """Dofs of each element's matrix: 18 displacements, [the stretch,] 4 potentials."""
        parts = [self.u_dofs]
        if self.dofs.stretch is not None:
            parts.append(np.full((len(self.u_dofs), 1), self.dofs.stretch))
        parts.append(self.mu_dofs)
        return np.concatenate(parts, axis=1)


def discretise(mesh: Mesh, layers, quadrature_order: int = 3,
               kinematics: str = "plane_strain", mixing: str = "pointwise") -> Discretisation:
    """Build the quadrature data and the fixed sparsity pattern.

    Parameters
    ----------
    mesh : Mesh
    layers : sequence of GelLayer
        Material of each ``mesh.layer`` tag.
    quadrature_order : int
        Gauss points per direction.
    kinematics : {"plane_strain", "generalised_plane_strain"}
        Out-of-plane stretch fixed at 1, or one uniform unknown stretch with
        zero net out-of-plane force.
    mixing : {"pointwise", "projected"}
        Evaluate the Flory-Huggins mixing energy (and the mobility) with the
        volume ratio at each quadrature point, or with its element-wise L2
        projection onto Q1 (the space of the mass balance's test functions),
        so that sub-element volume modes the mass balance cannot see do not
        feel the mixing energy. Experimental: "projected" lets a
        free pNIPAM block survive a 20 -> 65 C ramp in 56 s that stalls the
        pointwise form, changes the nominal bilayer cycle by 0.2 %, but its
        Newton fails on the drained manufactured solution with pNIPAM's own G.
    """
    layers = tuple(layers)
    if mesh.layer.max() >= len(layers):
        raise ValueError(f"mesh has layer tag {int(mesh.layer.max())} but only {len(layers)} materials were given")
    if kinematics not in KINEMATICS:
        raise ValueError(f"kinematics = {kinematics!r}; expected one of {list(KINEMATICS)}")
    if mixing not in MIXING:
        raise ValueError(f"mixing = {mixing!r}; expected one of {list(MIXING)}")
    n_dof_mesh = mesh.n_dof
    dofs = DofMap(mesh.n_nodes, mesh.n_vertices, n_dof_mesh if kinematics == "generalised_plane_strain" else None)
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
    mu_dofs = dofs.mu_dof(mesh.vertex_elements)
    layer_elements = tuple(np.flatnonzero(mesh.layer == tag) for tag in range(len(layers)))
    # the element-wise Q1 basis: on the nominal cycle P1 (1, x, y) took 148 steps and 1542 Newton
    # iterations against 68 and 344 (its extra soft sub-element mode slows Newton)
    P_basis = np.broadcast_to(N1, dV.shape + (4,)).copy()
    M1_inv = np.linalg.inv(np.einsum("eq,eqa,eqb->eab", dV, P_basis, P_basis))
    disc = Discretisation(mesh, layers, kinematics, dofs, N2, dN2, N1, dN1, dV, B, u_dofs, mu_dofs, mixing,
                          layer_elements,
                          M1_inv, P_basis, np.zeros(0, int), np.zeros(0, int), np.zeros(0, int))
    edofs = disc.elem_dofs
    n = dofs.n_dof
    rows = np.repeat(edofs, edofs.shape[1], axis=1).ravel()
    cols = np.tile(edofs, (1, edofs.shape[1])).ravel()
    unique, scatter = np.unique(rows.astype(np.int64) * n + cols, return_inverse=True)
    r, c = unique // n, unique % n
    indptr = np.concatenate([[0], np.cumsum(np.bincount(r, minlength=n))])
    return replace(disc, indptr=indptr, indices=c, scatter=scatter)


def _project(disc: Discretisation, values: np.ndarray, sel: np.ndarray | None = None) -> np.ndarray:
    """Element-wise L2 projection onto Q1 of values at the quadrature points, evaluated there; shape (e, q)."""
    Pb, dV, M_inv = disc.P_basis, disc.dV, disc.M1_inv
    if sel is not None:
        Pb, dV, M_inv = Pb[sel], dV[sel], M_inv[sel]
    coef = (M_inv @ ((values * dV)[:, None, :] @ Pb)[:, 0, :, None])[..., 0]  # (e, m)
    return (Pb @ coef[..., None])[..., 0]


def deformation_gradient(disc: Discretisation, U: np.ndarray) -> np.ndarray:
    """In-plane deformation gradient at every quadrature point, shape (e, q, 2, 2)."""
    e, q = disc.dV.shape
    return np.eye(2) + (disc.B @ U[disc.u_dofs][:, None, :, None])[..., 0].reshape(e, q, 2, 2)


def gel_kernel(disc: Discretisation, U: np.ndarray, U_prev: np.ndarray, T_K: float, dt_s: float,
               tangent: bool) -> tuple[np.ndarray, np.ndarray | None]:
    """The gel's bulk terms: stress divergence, out-of-plane force, solvent storage and flux.

    Returns the element residuals (e, n_e) and, with ``tangent``, the element
    matrices (e, n_e, n_e), in the layout of :attr:`Discretisation.elem_dofs`.
    """
    dofs = disc.dofs
    e, q = disc.dV.shape
    F = deformation_gradient(disc, U)
    F_prev = deformation_gradient(disc, U_prev)
    lam, lam_prev = dofs.stretch_z(U), dofs.stretch_z(U_prev)
    mu_e = U[disc.mu_dofs]
    mu = mu_e @ disc.N1.T  # (e, q)
    grad_mu = (mu_e[:, None, None, :] @ disc.dN1)[:, :, 0, :]  # (e, q, 2)
    P = np.empty((e, q, 5))
    A = np.empty((e, q, 5, 5)) if tangent else None
    dP_dmu = np.empty((e, q, 5))
    C = np.empty((e, q))
    C_prev = np.empty((e, q))
    mob = np.empty((e, q))  # D C / (R T)
    dmob_dC = np.empty((e, q))
    rate = 0.0 if np.isinf(dt_s) else 1.0 / dt_s
    Finv, J2 = inverse_2x2(F)
    J = J2 * lam
    projected = disc.mixing == "projected"
    J_bar = _project(disc, J) if projected else J  # what the mixing energy and the mobility see
    Pi_bar = np.empty((e, q))
    dPi_bar = np.empty((e, q))
    for layer, sel in zip(disc.layers, disc.layer_elements):
        if not sel.size:
            continue
        if np.any(J_bar[sel] <= layer.phi0):
            raise ValueError(f"{layer.name}: projected J = {float(J_bar[sel].min())!r} is at or below the polymer "
                             f"fraction phi0 = {layer.phi0:.6f}")
        J_prev = inverse_2x2(F_prev[sel])[1] * lam_prev
        viscous = {"viscous_modulus_Pa": layer.volume_viscosity_Pa_s * rate, "J_prev": J_prev}
        if projected:
            Pi_q, dPi_bar[sel] = gel.mixing_pressure(J_bar[sel], T_K, layer)
            Pi_bar[sel] = _project(disc, Pi_q, sel)
            P_l, A_l, dP_l, C_l = gel.gel_state(F[sel], lam, mu[sel], T_K, layer, tangent, Pi_bar[sel], **viscous)
        else:
            P_l, A_l, dP_l, C_l = gel.gel_state(F[sel], lam, mu[sel], T_K, layer, tangent, **viscous)
        P[sel], dP_dmu[sel], C[sel] = P_l, dP_l, C_l
        if tangent:
            A[sel] = A_l
        C_prev[sel] = (J_prev - layer.phi0) / gel.OMEGA
        D = float(layer.diffusivity(T_K))
        mob[sel] = D * (J_bar[sel] - layer.phi0) / (gel.OMEGA * gel.R_GAS * T_K)
        dmob_dC[sel] = D / (gel.R_GAS * T_K)
    B_cg = Finv @ np.swapaxes(Finv, -1, -2)  # F^-1 F^-T
    flux = mob[..., None] * (B_cg @ grad_mu[..., None])[..., 0]  # minus the reference flux, (e, q, 2)
    dV = disc.dV
    Bt = np.swapaxes(disc.B, -1, -2)  # (e, q, 18, 4)
    dNt = disc.dN1  # (e, q, 4, 2)
    gps = dofs.stretch is not None
    n_u = 18 + gps
    R_e = np.empty((e, n_u + 4))
    R_e[:, :18] = ((Bt @ P[..., :4, None])[..., 0] * dV[..., None]).sum(1)
    if gps:
        R_e[:, 18] = (P[..., 4] * dV).sum(1)  # each element's share of the net out-of-plane force
    R_e[:, n_u:] = (rate * (C - C_prev) * dV) @ disc.N1 + ((dNt @ flux[..., None])[..., 0] * dV[..., None]).sum(1)
    if not tangent:
        return R_e, None
    # tangent blocks as batched B^T D B products, summed over quadrature points
    w = dV[..., None, None]
    dC_df = -dP_dmu  # (J / Omega) g, (e, q, 5)
    # d(flux_J)/dF_kL = dmob/dC dC/dF_kL (B g)_J + mob dB_JK/dF_kL g_K,
    # dB_JK/dF_kL = -F^-1_Jk B_LK - B_JL F^-1_Kk; the stretch enters through C only
    Bg = (B_cg @ grad_mu[..., None])[..., 0]
    Fg = (np.swapaxes(Finv, -1, -2) @ grad_mu[..., None])[..., 0]
    dflux_F = -(mob[..., None, None, None] * (Finv[..., :, :, None] * Bg[..., None, None, :]
                                              + B_cg[..., :, None, :] * Fg[..., None, :, None])).reshape(e, q, 2, 4)
    Ke = np.empty((e, n_u + 4, n_u + 4))
    # sums over the quadrature points as one product per element: (q 4) rows of B stacked
    B_stack = disc.B.reshape(e, q * 4, 18)
    Bt_stack = np.swapaxes(B_stack, 1, 2)  # (e, 18, 4 q)
    Ke[:, :18, :18] = Bt_stack @ ((A[..., :4, :4] * w) @ disc.B).reshape(e, q * 4, 18)
    Ke[:, :18, n_u:] = Bt_stack @ ((dP_dmu[..., :4] * dV[..., None])[..., None] * disc.N1[None, :, None, :]).reshape(
        e, q * 4, 4)
    coupling = (rate * disc.N1[None, :, :, None] * dC_df[..., None, :4] + dNt @ dflux_F) * w  # (e, q, 4, 4)
    Ke[:, n_u:, :18] = np.swapaxes(coupling, 1, 2).reshape(e, 4, q * 4) @ B_stack
    Ke[:, n_u:, n_u:] = (dNt @ (mob[..., None, None] * B_cg) @ np.swapaxes(dNt, -1, -2) * w).sum(1)
    if gps:
        Ke[:, :18, 18] = ((Bt @ A[..., :4, 4:5])[..., 0] * dV[..., None]).sum(1)
        Ke[:, 18, :18] = ((A[..., 4:5, :4] @ disc.B)[..., 0, :] * dV[..., None]).sum(1)
        Ke[:, 18, 18] = (A[..., 4, 4] * dV).sum(1)
        Ke[:, 18, n_u:] = ((dP_dmu[..., 4] * dV) @ disc.N1)
        Ke[:, n_u:, 18] = (rate * dC_df[..., 4] * dV) @ disc.N1
    # projected mixing term: K += W^T M^-1 H M^-1 W with W = int N1 (J g . B) dV, H = int N1 dPi(J_bar) N1 dV
    JgB = J[..., None] * (np.swapaxes(Finv, -1, -2).reshape(e, q, 1, 4) @ disc.B)[..., 0, :]  # dJ/du_e, (e, q, 18)
    if gps:
        JgB = np.concatenate([JgB, J2[..., None]], axis=-1)  # dJ/dstretch = det F
    if projected:
        Pb = disc.P_basis
        W = np.swapaxes(dV[..., None] * Pb, 1, 2) @ JgB
        MW = disc.M1_inv @ W
        H = np.einsum("eq,eqa,eqb->eab", dV * dPi_bar, Pb, Pb)
        Ke[:, :n_u, :n_u] += np.swapaxes(MW, 1, 2) @ H @ MW
        dJbar = Pb @ MW  # dJ_bar/du_e at the quadrature points, (e, q, n_u)
    else:
        dJbar = JgB
    # the mobility follows the content C_bar = (J_bar - phi0) / Omega
    X = (dNt @ Bg[..., None])[..., 0] * (dV * dmob_dC / gel.OMEGA)[..., None]  # (e, q, 4)
    Ke[:, n_u:, :n_u] += np.swapaxes(X, 1, 2) @ dJbar
    return R_e, Ke


def body_force_kernel(disc: Discretisation, body_force: np.ndarray) -> np.ndarray:
    """Element residuals (e, n_e) of a dead load, N/m^3 per reference volume: uniform (2,) or per point (e, q, 2)."""
    e, q = disc.dV.shape
    R_e = np.zeros((e, disc.elem_dofs.shape[1]))
    body_force = np.asarray(body_force, dtype=float)
    if body_force.ndim == 1:  # uniform: b_i int N_a dV
        R_e[:, :18] = -((disc.dV @ disc.N2)[:, :, None] * body_force).reshape(e, 18)
    else:
        R_e[:, :18] = -np.einsum("eqi,qa,eq->eai", np.broadcast_to(body_force, (e, q, 2)), disc.N2,
                                 disc.dV).reshape(e, 18)
    return R_e


def solvent_source_kernel(disc: Discretisation, solvent_source: np.ndarray) -> np.ndarray:
    """Element residuals (e, n_e) of a prescribed solvent supply, mol/(m^3 s) at the quadrature points (e, q)."""
    R_e = np.zeros((len(disc.dV), disc.elem_dofs.shape[1]))
    R_e[:, -4:] = -(np.asarray(solvent_source, dtype=float) * disc.dV) @ disc.N1
    return R_e


#: A form kernel: ``kernel(disc, U, U_prev, T_K, dt_s, tangent) -> (R_e, K_e or None)`` in the element layout.
#: A kernel with a method ``accumulate(disc, U, U_prev, T_K, dt_s, R_e, K_e or None)`` adds its terms in place
#: instead (``assemble`` then calls that).
FormKernel = Callable[[Discretisation, np.ndarray, np.ndarray, float, float, bool], tuple]


def assemble(disc: Discretisation, U: np.ndarray, U_prev: np.ndarray, T_K: float, dt_s: float,
             body_force: np.ndarray | None = None, timings: dict | None = None,
             solvent_source: np.ndarray | None = None, tangent: bool = True,
             kernels: tuple = (), bulk: FormKernel | None = None,
             csr: bool = True) -> tuple[np.ndarray, "scipy.sparse.csr_matrix | np.ndarray | None"]:
    """Residual (n_dof,) and tangent (CSR) at ``U`` after a step ``dt_s`` from ``U_prev``.

    The sum of form kernels over the fixed scatter: the gel's bulk terms
    (:func:`gel_kernel`), the dead load, a solvent source, and any ``kernels``
    given (e.g. contact); a new term is a new kernel.

    Parameters
    ----------
    U, U_prev : ndarray, shape (n_dof,)
    T_K : float
        Bath (and body) temperature at the end of the step, K.
    dt_s : float
        Step length in s; ``np.inf`` for the steady problem.
    body_force : ndarray, shape (2,) or (e, q, 2), optional
        Force per reference volume, N/m^3: uniform, or at every quadrature point
        (for manufactured solutions). It does not depend on ``U`` (a dead load).
        None: no load.
    timings : dict, optional
        If given, receives ``element_s`` (material and element matrices) and
        ``scatter_s`` (residual and matrix scatter) for benchmarks.
    solvent_source : ndarray, shape (e, q), optional
        Solvent supplied per reference volume and time at the quadrature points,
        mol/(m^3 s) (for manufactured solutions); independent of ``U``.
    tangent : bool
        If False, only the residual is computed and ``None`` is returned for
        the tangent (chord Newton iterations need no new matrix).
    kernels : tuple of FormKernel
        Further terms, each returning element residuals and matrices.
    bulk : FormKernel, optional
        The gel's bulk terms; default the compiled
        :func:`fea.fem.compiled_gel.gel_kernel_compiled` (the same numbers as
        :func:`gel_kernel`, to round-off, 4-5 times faster).
    csr : bool
        Return the tangent as a SciPy CSR matrix; if False, its data array
        only, in the order of ``disc.indices`` (Newton's factorisations need
        no more, and building the matrix costs a quarter of a millisecond).
    """
    start = time.perf_counter()
    if bulk is None:
        from fea.fem.compiled_gel import gel_kernel_compiled as bulk  # deferred: ~0.5 s (numba) (design.md, sec. 10)
    R_e, K_e = bulk(disc, U, U_prev, T_K, dt_s, tangent)
    if body_force is not None and np.asarray(body_force).any():
        b = np.asarray(body_force, dtype=float)
        if b.ndim == 1:  # a uniform dead load: the same element residuals at every assembly
            key = ("body_force", b.tobytes())
            if key not in disc.memo:
                disc.memo[key] = body_force_kernel(disc, b)
            R_e += disc.memo[key]
        else:
            R_e += body_force_kernel(disc, b)
    if solvent_source is not None:
        R_e += solvent_source_kernel(disc, solvent_source)
    for kernel in kernels:
        accumulate = getattr(kernel, "accumulate", None)
        if accumulate is not None:  # adds into the element arrays in place
            accumulate(disc, U, U_prev, T_K, dt_s, R_e, K_e if tangent else None)
            continue
        R_k, K_k = kernel(disc, U, U_prev, T_K, dt_s, tangent)
        R_e += R_k
        if tangent and K_k is not None:
            K_e += K_k
    mid = time.perf_counter()
    n = disc.n_dof
    R = np.bincount(disc.elem_dofs.ravel(), weights=R_e.ravel(), minlength=n)
    K = None
    if tangent:
        K = np.bincount(disc.scatter, weights=K_e.ravel(), minlength=len(disc.indices))
        if csr:
            import scipy.sparse as sp  # deferred: ~0.25 s (docs/design.md, section 10)

            K = sp.csr_matrix((K, disc.indices, disc.indptr), shape=(n, n))
    if timings is not None:
        timings["element_s"] = mid - start
        timings["scatter_s"] = time.perf_counter() - mid
    return R, K
