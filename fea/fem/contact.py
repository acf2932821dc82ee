"""A rigid flat floor: smoothed penalty contact and regularised Coulomb friction, as a form kernel.

The floor is ``y = 0``. On every outer boundary edge of the body, at its three
nodes (3-point Gauss-Lobatto, Simpson's weights, reference length ``dS``), with the gap ``g = y`` (the
current height) and the slip of the step ``s = u_x - u_x,prev`` (so ``v = s / dt``)::

    normal traction      p(g) = k_n g_s softplus(-g / g_s)            (>= 0, pushes up)
    tangential traction  t(g, s) = -p(g) [mu_k s / sqrt(s^2 + s_0^2) + s / (v_d dt)]

and the residual gets ``R_u[a, y] -= int p N_a dS`` and
``R_u[a, x] -= int t N_a dS``. The softplus is a C-infinity penalty: it equals
``k_n (-g)`` once the penetration exceeds a few ``g_s`` and decays like
``exp(-g / g_s)`` above the floor, so Newton never sees an active-set jump
and needs no frozen set. Friction is Coulomb's, regularised in the slip
increment (a length ``s_0``, so the stick stiffness ``mu_k p / s_0`` does not
grow when the stepper cuts ``dt``): below ``mu_k p`` a contact point slips by
at most ``s_0 r / sqrt(1 - r^2)`` per step at load ratio ``r`` (the "stick"
error), above it a drag proportional to the contact pressure (a lubricated
contact) sets the sliding speed, ``v = v_d (t / p - mu_k)``.
Rate-independent Coulomb friction has no speed for a pull above ``mu_k p``;
the drag supplies it, and ``v_d`` must be large enough that ``v / v_d`` is
negligible against ``mu_k`` at the speeds of the motion studied. With
``dt = inf`` (a drained solve) friction vanishes.

The kernel is unsymmetric (friction depends on ``p``); its tangent is exact.
The floor does not change the solvent problem: the contact surface is in the
bath (``mu = 0``) like every other outer surface.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fea.fem.mesh import Mesh

__all__ = ["FloorContact", "floor_kernel", "floor_tractions", "contact_statistics"]

#: Element edges as (corner, mid-side, corner) positions in the element, counter-clockwise (fea.fem.mesh).
_EDGES = np.array([[0, 4, 1], [1, 5, 2], [2, 6, 3], [3, 7, 0]])


@dataclass(frozen=True)
class FloorContact:
    """Floor contact and friction parameters (SI).

    Attributes
    ----------
    stiffness_Pa_per_m : float
        Penalty ``k_n``: traction per penetration, Pa/m.
    smoothing_m : float
        Softplus width ``g_s``, m.
    friction_coefficient : float
        Kinetic Coulomb coefficient ``mu_k``.
    slip_scale_m : float
        Friction regularisation ``s_0``: the slip per step at which friction reaches
        ``mu_k p / sqrt(2)``, m.
    drag_velocity_m_s : float
        Sliding speed ``v_d`` at which the drag equals the normal traction, m/s.
    """

    stiffness_Pa_per_m: float = 1e9
    smoothing_m: float = 1e-10
    friction_coefficient: float = 0.1
    slip_scale_m: float = 1e-8
    drag_velocity_m_s: float = 1e-5

    def __post_init__(self) -> None:
        for key in ("stiffness_Pa_per_m", "smoothing_m", "slip_scale_m", "drag_velocity_m_s"):
            value = getattr(self, key)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"floor contact {key} must be positive and finite, got {value!r}")
        if not (np.isfinite(self.friction_coefficient) and self.friction_coefficient >= 0):
            raise ValueError(f"floor contact friction_coefficient must be >= 0 and finite, "
                             f"got {self.friction_coefficient!r}")


@dataclass(frozen=True)
class _Edges:
    element: np.ndarray  # (m,) owning element of each outer edge
    local: np.ndarray  # (m, 3) positions of its nodes in the element
    nodes: np.ndarray  # (m, 3) node indices
    N: np.ndarray  # (g, 3) edge shape functions at the Gauss points
    dS: np.ndarray  # (m, g) reference length weights


def _outer_edges(mesh: Mesh) -> _Edges:
    edges = mesh.elements[:, _EDGES]  # (e, 4, 3)
    flat = edges.reshape(-1, 3)
    key = np.sort(flat[:, [0, 2]], axis=1)
    _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    outer = np.flatnonzero(counts[inverse.ravel()] == 1)
    element, which = np.divmod(outer, 4)
    # 3-point Gauss-Lobatto (Simpson) points: the edge's own nodes, so no corner can sink between
    # Gauss points (a bending strip's end corners dipped 2.8 um into the floor with Gauss-Legendre)
    t, w = np.array([-1.0, 0.0, 1.0]), np.array([1.0, 4.0, 1.0]) / 3.0
    N = np.column_stack([0.5 * t * (t - 1), 1 - t**2, 0.5 * t * (t + 1)])  # corner, mid, corner
    length = np.linalg.norm(mesh.nodes[flat[outer, 2]] - mesh.nodes[flat[outer, 0]], axis=1)
    return _Edges(element, _EDGES[which], flat[outer], N, 0.5 * length[:, None] * w[None, :])


def floor_tractions(contact: FloorContact, gap: np.ndarray, slip: np.ndarray, dt_s: float) -> tuple:
    """Tractions and their derivatives at contact points, for a step of ``dt_s`` (s; ``inf``: no friction).

    Returns
    -------
    p, dp_dg, t, dt_dg, dt_ds : ndarray
        Normal traction (Pa, upwards on the body), its derivative in the gap,
        the tangential traction (Pa, along x) and its derivatives in the gap
        and in the slip of the step.
    """
    s = contact.smoothing_m
    z = -gap / s
    p = contact.stiffness_Pa_per_m * s * np.logaddexp(0.0, z)
    dp_dg = -contact.stiffness_Pa_per_m * 0.5 * (1.0 + np.tanh(0.5 * z))  # the logistic function, overflow-free
    if np.isinf(dt_s):
        zero = np.zeros_like(p)
        return p, dp_dg, zero, zero, zero
    root = np.sqrt(slip**2 + contact.slip_scale_m**2)
    mu, drag = contact.friction_coefficient, 1.0 / (contact.drag_velocity_m_s * dt_s)
    resistance = mu * slip / root + drag * slip
    d_resistance = mu * contact.slip_scale_m**2 / root**3 + drag
    return p, dp_dg, -p * resistance, -dp_dg * resistance, -p * d_resistance


def floor_kernel(mesh: Mesh, contact: FloorContact, n_element_dofs: int):
    """The floor as a :data:`fea.fem.assembly.FormKernel` for ``assemble(..., kernels=(...))``.

    Parameters
    ----------
    mesh : Mesh
    contact : FloorContact
    n_element_dofs : int
        Width of the element layout (``Discretisation.elem_dofs.shape[1]``); the
        displacements are its first 18 entries.
    """
    edges = _outer_edges(mesh)
    X = mesh.nodes[edges.nodes]  # (m, 3, 2)
    cols = 2 * edges.local  # (m, 3): x entry of each edge node in the element layout

    def kernel(disc, U, U_prev, T_K, dt_s, tangent):
        n_el = len(mesh.elements)
        u = U[2 * edges.nodes[..., None] + np.arange(2)]  # (m, 3, 2)
        u_prev = U_prev[2 * edges.nodes[..., None] + np.arange(2)]
        y = (X[..., 1] + u[..., 1]) @ edges.N.T  # (m, g)
        slip = (u[..., 0] - u_prev[..., 0]) @ edges.N.T
        p, dp_dg, t, dt_dg, dt_ds = floor_tractions(contact, y, slip, dt_s)
        R_e = np.zeros((n_el, n_element_dofs))
        fy = -(p * edges.dS) @ edges.N  # (m, 3)
        fx = -(t * edges.dS) @ edges.N
        np.add.at(R_e, (edges.element[:, None], cols + 1), fy)
        np.add.at(R_e, (edges.element[:, None], cols), fx)
        if not tangent:
            return R_e, None
        K_e = np.zeros((n_el, n_element_dofs, n_element_dofs))
        NN = edges.N[:, :, None] * edges.N[:, None, :]  # (g, 3, 3)
        kyy = -np.einsum("mg,gab->mab", dp_dg * edges.dS, NN)
        kxy = -np.einsum("mg,gab->mab", dt_dg * edges.dS, NN)
        kxx = -np.einsum("mg,gab->mab", dt_ds * edges.dS, NN)
        rows, colsb = cols[:, :, None], cols[:, None, :]
        e3 = edges.element[:, None, None]
        np.add.at(K_e, (e3, rows + 1, colsb + 1), kyy)
        np.add.at(K_e, (e3, rows, colsb + 1), kxy)
        np.add.at(K_e, (e3, rows, colsb), kxx)
        return R_e, K_e

    kernel.edges = edges  # for contact_statistics
    return kernel


def contact_statistics(mesh: Mesh, contact: FloorContact, U: np.ndarray, U_prev: np.ndarray,
                       dt_s: float, kernel=None) -> dict:
    """Contact length, sliding fraction and net floor forces of a step from ``U_prev`` to ``U``.

    Returns
    -------
    dict
        ``contact_length_m`` (reference length where ``p`` exceeds 1 % of its
        largest value), ``sliding_fraction`` (the part of it sliding faster than
        ``10 v_s``, where friction is within 0.5 % of ``mu_k p``),
        ``normal_force_N_per_m`` and ``friction_force_N_per_m`` (per unit width).
    """
    edges = kernel.edges if kernel is not None else _outer_edges(mesh)
    X = mesh.nodes[edges.nodes]
    u = U[2 * edges.nodes[..., None] + np.arange(2)]
    u_prev = U_prev[2 * edges.nodes[..., None] + np.arange(2)]
    y = (X[..., 1] + u[..., 1]) @ edges.N.T
    slip = (u[..., 0] - u_prev[..., 0]) @ edges.N.T
    p, _, t, _, _ = floor_tractions(contact, y, slip, dt_s)
    touching = p > 0.01 * max(float(p.max()), 1e-300)
    sliding = touching & (np.abs(slip) > 10 * contact.slip_scale_m)
    length = float((edges.dS * touching).sum())
    return {"contact_length_m": length,
            "sliding_fraction": float((edges.dS * sliding).sum()) / length if length else 0.0,
            "normal_force_N_per_m": float((p * edges.dS).sum()),
            "friction_force_N_per_m": float((t * edges.dS).sum())}
