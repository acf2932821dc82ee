"""The assembled tangent against central finite differences of the assembled residual.

Random states of a two-material bilayer mesh (strains of a few per cent,
``mu`` of order 100 J/mol, a finite step and a body force), in plane strain
and, when available, generalised plane strain (with the out-of-plane
stretch unknown). The finite differences use steps of 1e-10 m, 1e-4 J/mol
and 1e-7 (stretch). Differences are relative to the largest entry of each
block (the blocks have different units: a global scale would hide the
solvent rows); truncation and rounding make them about 1e-9, so the
tolerance is 1e-6.
"""

from __future__ import annotations

import numpy as np

from fea.fem.assembly import assemble, discretise
from fea.fem.material import PAAM, PNIPAM
from fea.fem.mesh import layered_rectangle
from fea.verify.bending import supports_kinematics

__all__ = ["tangent_check", "TANGENT_TOLERANCE"]

TANGENT_TOLERANCE = 1e-6


def _worst(kinematics: str, states: int, seed: int) -> float:
    rng = np.random.default_rng(seed)
    mesh = layered_rectangle(4e-4, [1e-4, 1e-4], nx=2, ny_per_layer=1)
    kw = {} if kinematics == "plane_strain" else {"kinematics": kinematics}
    disc = discretise(mesh, [PNIPAM, PAAM], **kw)
    n, n_dof = mesh.n_nodes, disc.n_dof
    kind = np.zeros(n_dof, dtype=int)
    kind[2 * n:2 * n + mesh.n_vertices] = 1
    kind[2 * n + mesh.n_vertices:] = 2
    h = np.array([1e-10, 1e-4, 1e-7])[kind]  # m, J/mol, stretch
    body = np.array([0.0, -981.0])
    worst = 0.0
    for _ in range(states):
        U = np.zeros(n_dof)
        U[: 2 * n] = 0.03 * mesh.nodes.ravel() + 2e-6 * rng.normal(size=2 * n)
        U[2 * n:2 * n + mesh.n_vertices] = rng.normal(scale=100.0, size=mesh.n_vertices)
        U[kind == 2] = 0.02 * rng.normal(size=int((kind == 2).sum()))
        U_prev = U + 1e-6 * rng.normal(size=n_dof)
        T, dt = 300.0 + 30.0 * rng.random(), 600.0
        K = assemble(disc, U, U_prev, T, dt, body)[1].toarray()
        fd = np.empty_like(K)
        for j in range(n_dof):
            d = np.zeros_like(U)
            d[j] = h[j]
            fd[:, j] = (assemble(disc, U + d, U_prev, T, dt, body)[0]
                        - assemble(disc, U - d, U_prev, T, dt, body)[0]) / (2 * h[j])
        # relative to the largest entry of the same block (rows: forces, solvent rates, the stretch
        # equation; columns: displacements, potentials, the stretch), which have different units
        for r in np.unique(kind):
            for c in np.unique(kind):
                block = np.ix_(kind == r, kind == c)
                scale = np.abs(K[block]).max()
                if scale > 0:
                    worst = max(worst, float(np.abs(fd[block] - K[block]).max() / scale))
    return worst


def tangent_check(states: int = 3, seed: int = 0) -> dict:
    """Largest relative difference between the assembled and the finite-difference tangent.

    Returns
    -------
    dict
        ``max_rel_error`` (plane strain; the historical entry), ``error``,
        ``tolerance``, and ``generalised_plane_strain``: the same for that
        kinematics (or a skip note).
    """
    ps = _worst("plane_strain", states, seed)
    out = {"states": states, "max_rel_error": ps, "error": ps, "tolerance": TANGENT_TOLERANCE,
           "kind": "verification"}
    if supports_kinematics():
        gps = _worst("generalised_plane_strain", states, seed)
        out["generalised_plane_strain"] = {"max_rel_error": gps, "error": gps, "tolerance": TANGENT_TOLERANCE,
                                           "kind": "verification"}
    else:
        out["generalised_plane_strain"] = {"kind": "skipped", "note": "discretise() has no kinematics= yet"}
    return out
