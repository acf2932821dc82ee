"""Homogeneous free swelling: the FE free block against the minimum of the free energy.

The reference stretch comes from :func:`fea.verify.reference.equilibrium_stretch`
(a grid search and a root of the complex-step derivative of the free
energy written in the check), not from :mod:`fea.fem.material`.

* Plane strain (out-of-plane stretch 1): the in-plane stretch ``l`` of
  ``psi(l, l, 1)``; the FE block is ``discretise(..., kinematics="plane_strain")``.
* Generalised plane strain with a free out-of-plane stretch and zero net
  out-of-plane force: free 3-D swelling, ``psi(l, l, l)``; docs/design.md, section 5.1
  states +8.49 %, +4.63 % and -1.41 % at 20, 41 and 65 C.

The tolerance is 0.05 % on the linear strain (the FE block is homogeneous, so
its error is rounding and the Newton tolerance; the margin is for the
solver's tolerances). The values of docs/design.md are given to 0.01 %, so the
reference is checked against them to half the last digit (0.005 %).
"""

from __future__ import annotations

import numpy as np

from fea.fem.assembly import discretise
from fea.fem.material import PAAM, PNIPAM, free_swelling_J
from fea.fem.mesh import layered_rectangle
from fea.fem.newton import solve_step
from fea.verify.bending import supports_kinematics
from fea.verify.reference import REF_PAAM, REF_PNIPAM, equilibrium_stretch, from_layer

__all__ = ["free_swelling", "free_swelling_3d", "material_constants", "STRAIN_TOLERANCE", "STATED_STRAINS"]

STRAIN_TOLERANCE = 5e-4
#: docs/design.md, section 5.1: free 3-D linear swelling strain of pNIPAM relative to the cured state.
STATED_STRAINS = {20.0: 0.0849, 41.0: 0.0463, 65.0: -0.0141}
_NEWTON = {"tol_residual": 1e-10, "tol_increment": 1e-10}


def _free_block(T_K: float, kinematics: str, nx: int = 2, ny: int = 2) -> tuple[float, float]:
    """FE free pNIPAM block in the bath at ``T_K``: (in-plane stretch ``sqrt(mean J_2d)``, out-of-plane stretch)."""
    mesh = layered_rectangle(4e-4, [2e-4], nx=nx, ny_per_layer=ny)
    kw = {} if kinematics == "plane_strain" else {"kinematics": kinematics}
    disc = discretise(mesh, [PNIPAM], **kw)
    n = mesh.n_nodes
    corner, right = mesh.boundaries["left"][0], mesh.boundaries["bottom"][-1]
    fixed = np.concatenate([[2 * corner, 2 * corner + 1, 2 * right + 1], 2 * n + np.arange(mesh.n_vertices)])
    U0 = np.zeros(disc.n_dof)
    U = solve_step(disc, U0, U0, T_K, np.inf, fixed, **_NEWTON).U
    F = np.eye(2) + np.einsum("eai,eqaJ->eqiJ", U[disc.u_dofs].reshape(-1, 9, 2), disc.dN2)
    J = F[..., 0, 0] * F[..., 1, 1] - F[..., 0, 1] * F[..., 1, 0]
    J2 = float((J * disc.dV).sum() / disc.dV.sum())
    stretch_z = 1.0 if kinematics == "plane_strain" else 1.0 + float(U[disc.n_dof - 1])
    return float(np.sqrt(J2)), stretch_z


def free_swelling(temperatures_C=(20, 30, 41, 45, 50, 60, 65), nx: int = 2, ny: int = 2) -> list[dict]:
    """Plane strain: FE in-plane stretch of the free block against the free-energy minimum ``psi(l, l, 1)``.

    ``volume_ratio_*`` is ``J = l^2``; ``rel_error`` its relative error;
    ``error`` the strain difference that is checked.
    """
    out = []
    for T_C in temperatures_C:
        T = T_C + 273.15
        lam_fe, _ = _free_block(T, "plane_strain", nx, ny)
        lam = equilibrium_stretch(T, REF_PNIPAM, "plane_strain")
        out.append({"T_C": float(T_C), "volume_ratio_fe": lam_fe**2, "volume_ratio_analytic": lam**2,
                    "rel_error": abs(lam_fe**2 / lam**2 - 1), "strain_fe": lam_fe - 1, "strain_reference": lam - 1,
                    "error": abs(lam_fe - lam), "tolerance": STRAIN_TOLERANCE, "kind": "verification"})
    return out


def free_swelling_3d(temperatures_C=(20, 41, 65)) -> list[dict]:
    """Free 3-D swelling: the reference against the strains of docs/design.md and the generalised-plane-strain FE block.

    Per temperature two entries: ``source = "design"`` (the free-energy minimum
    ``psi(l, l, l)`` against the value of docs/design.md) and ``source = "fe_gps"`` (the FE
    block's in-plane and out-of-plane strains against the minimum; skipped
    when :func:`fea.fem.assembly.discretise` has no ``kinematics``).
    """
    out = []
    for T_C in temperatures_C:
        T = T_C + 273.15
        strain = equilibrium_stretch(T, REF_PNIPAM, "isotropic") - 1
        if float(T_C) in STATED_STRAINS:
            design = STATED_STRAINS[float(T_C)]
            out.append({"T_C": float(T_C), "source": "design", "strain_reference": strain, "strain_design": design,
                        "error": abs(strain - design), "tolerance": 5e-5, "kind": "verification"})
        entry = {"T_C": float(T_C), "source": "fe_gps", "strain_reference": strain}
        if not supports_kinematics():
            out.append(entry | {"kind": "skipped", "note": "discretise() has no kinematics= yet"})
            continue
        lam_fe, lam_z = _free_block(T, "generalised_plane_strain")
        out.append(entry | {"strain_fe": lam_fe - 1, "strain_z_fe": lam_z - 1,
                            "error": max(abs(lam_fe - 1 - strain), abs(lam_z - 1 - strain)),
                            "tolerance": STRAIN_TOLERANCE, "kind": "verification"})
    return out


def material_constants() -> list[dict]:
    """The solver's material parameters and formulas against docs/design.md, section 5.1, and :mod:`fea.verify.reference`.

    * parameters: every field of ``PNIPAM`` and ``PAAM`` against the values typed into
      :mod:`fea.verify.reference` (relative difference, must be 0 to rounding);
    * :func:`fea.fem.material.free_swelling_J` (used by other code, not by the FE
      residual) in plane strain and 3-D against the free-energy minimum.
    """
    out = []
    for layer, ref in ((PNIPAM, REF_PNIPAM), (PAAM, REF_PAAM)):
        mine = from_layer(layer)
        diffs = [abs(getattr(mine, f) / getattr(ref, f) - 1) for f in ("G", "chi_sw", "chi_col", "D_cold", "D_hot",
                                                                         "T_tr", "width")]
        out.append({"name": f"{layer.name} parameters vs the strains of docs/design.md", "error": float(max(diffs)),
                    "tolerance": 1e-12, "kind": "verification"})
    worst = 0.0
    for T_C in (20, 41, 65):
        T = T_C + 273.15
        for plane, kin, power in ((True, "plane_strain", 2), (False, "isotropic", 3)):
            lam = equilibrium_stretch(T, REF_PNIPAM, kin)
            worst = max(worst, abs(free_swelling_J(T, PNIPAM, plane_strain=plane) / lam**power - 1))
    out.append({"name": "material.free_swelling_J vs free-energy minimum", "error": worst, "tolerance": 1e-10,
                "kind": "verification"})
    return out
