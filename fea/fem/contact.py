"""A rigid flat floor as a form kernel: the contact points on the body's outer edges and their terms.

The law at each point (penalty contact, elastoplastic Coulomb friction, the bath's drag) is
:mod:`fea.fem.friction`'s; this module places the points (Gauss-Lobatto on every outer quadratic
edge), assembles the law's tractions and exact tangent into the residual and the matrix
(:class:`FloorKernel`, with the friction anchors as its state), and finds the rigid x shift that
balances the net friction against the applied pull (:func:`rigid_balance_shift`). The floor does not
change the solvent problem: the contact surface is in the bath (``mu = 0``) like every other outer surface.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fea.fem.friction import LOBATTO, FloorContact, friction_resistance, normal_traction
from fea.fem.mesh import Mesh

__all__ = ["LOBATTO", "FloorContact", "FloorKernel", "floor_kernel", "normal_traction", "friction_resistance",
           "rigid_balance_shift"]

#: Element edges as (corner, mid-side, corner) positions in the element, counter-clockwise (fea.fem.mesh).
_EDGES = np.array([[0, 4, 1], [1, 5, 2], [2, 6, 3], [3, 7, 0]])
@dataclass(frozen=True)
class _Edges:
    element: np.ndarray  # (m,) owning element of each outer edge
    local: np.ndarray  # (m, 3) positions of its nodes in the element
    nodes: np.ndarray  # (m, 3) node indices
    N: np.ndarray  # (g, 3) edge shape functions at the Gauss points
    dS: np.ndarray  # (m, g) reference length weights


def _outer_edges(mesh: Mesh, points: int = 3) -> _Edges:
    edges = mesh.elements[:, _EDGES]  # (e, 4, 3)
    flat = edges.reshape(-1, 3)
    key = np.sort(flat[:, [0, 2]], axis=1)
    _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    outer = np.flatnonzero(counts[inverse.ravel()] == 1)
    element, which = np.divmod(outer, 4)
    # Gauss-Lobatto points include the edge's end nodes, so no corner can sink between points (a bending
    # strip's end corners dipped 2.8 um into the floor with Gauss-Legendre)
    t, w = LOBATTO[points]
    N = np.column_stack([0.5 * t * (t - 1), 1 - t**2, 0.5 * t * (t + 1)])  # corner, mid, corner
    length = np.linalg.norm(mesh.nodes[flat[outer, 2]] - mesh.nodes[flat[outer, 0]], axis=1)
    return _Edges(element, _EDGES[which], flat[outer], N, 0.5 * length[:, None] * w[None, :])


class FloorKernel:
    """The floor as a :data:`fea.fem.assembly.FormKernel` for ``assemble(..., kernels=(...))``, with its state.

    The state is the friction anchors (one per contact point, m): set them with
    :meth:`reset` before the first step with friction, advance them with
    :meth:`accept` after every accepted step (the return mapping's update).

    Parameters
    ----------
    mesh : Mesh
    contact : FloorContact
    n_element_dofs : int
        Width of the element layout (``Discretisation.elem_dofs.shape[1]``); the
        displacements are its first 18 entries.
    """

    def __init__(self, mesh: Mesh, contact: FloorContact, n_element_dofs: int) -> None:
        self.mesh = mesh
        self.contact = contact
        self.n_element_dofs = n_element_dofs
        self.edges = _outer_edges(mesh, contact.points_per_edge)
        self._X = mesh.nodes[self.edges.nodes]  # (m, 3, 2)
        self._cols = 2 * self.edges.local  # (m, 3): x entry of each edge node in the element layout
        self.anchor: np.ndarray | None = None  # (m, g), m

    def _points(self, U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Height and x displacement (m) of every contact point, shape (m, g) each."""
        u = U[2 * self.edges.nodes[..., None] + np.arange(2)]  # (m, 3, 2)
        return (self._X[..., 1] + u[..., 1]) @ self.edges.N.T, u[..., 0] @ self.edges.N.T

    def _elastic_slip(self, ux: np.ndarray, dt_s: float) -> np.ndarray:
        if self.anchor is None:
            if np.isinf(dt_s):
                return np.zeros_like(ux)  # a drained solve has no friction
            raise RuntimeError("FloorKernel.reset(U) must set the friction anchors before a step with friction")
        return ux - self.anchor

    def _drag_per_displacement(self, dt_s: float) -> float:
        """The bath's drag traction per unit move in a step of ``dt_s`` (Pa/m; 0 in a drained solve)."""
        return self.contact.bath_drag_Pa_s_per_m / dt_s if np.isfinite(dt_s) else 0.0

    def _point_moves(self, U: np.ndarray, U_prev: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """x and y moves (m) of every contact point over the step, shape (m, g) each."""
        du = (U - U_prev)[2 * self.edges.nodes[..., None] + np.arange(2)]  # (m, 3, 2)
        return du[..., 0] @ self.edges.N.T, du[..., 1] @ self.edges.N.T

    def reset(self, U: np.ndarray) -> None:
        """Anchor every contact point where it is in ``U`` (no friction force stored)."""
        self.anchor = self._points(U)[1]

    def accept(self, U: np.ndarray, dt_s: float) -> None:
        """Advance the anchors to the accepted state ``U`` of a step of ``dt_s`` (s)."""
        y, ux = self._points(U)
        if np.isinf(dt_s):
            self.anchor = ux
            return
        p, _ = normal_traction(self.contact, y)
        self.anchor = self.anchor + friction_resistance(self.contact, p, self._elastic_slip(ux, dt_s), dt_s)[3]

    def __call__(self, disc, U, U_prev, T_K, dt_s, tangent):
        R_e = np.zeros((len(self.mesh.elements), self.n_element_dofs))
        K_e = np.zeros((len(self.mesh.elements), self.n_element_dofs, self.n_element_dofs)) if tangent else None
        self.accumulate(disc, U, U_prev, T_K, dt_s, R_e, K_e)
        return R_e, K_e

    def accumulate(self, disc, U, U_prev, T_K, dt_s, R_e: np.ndarray, K_e: np.ndarray | None) -> None:
        """Add the floor's terms into element residuals ``R_e`` and matrices ``K_e`` (None: residual only).

        Compiled (:func:`fea.fem.compiled_floor.floor_terms`); :meth:`reference` is
        the same in NumPy. :func:`fea.fem.assembly.assemble` calls this in
        place of ``__call__`` (no temporary element arrays).
        """
        from fea.fem.compiled_floor import floor_terms  # deferred: ~0.25 s (numba) (docs/design.md, section 10)

        c = self.contact
        friction = bool(np.isfinite(dt_s))
        if friction and self.anchor is None:
            self._elastic_slip(np.zeros(1), dt_s)  # raises: the anchors must be set
        beta = 1.0 / (c.drag_velocity_m_s * dt_s) if friction else 0.0
        gamma = beta * c.stick_slip_m / (c.friction_coefficient + beta * c.stick_slip_m)
        anchor = self.anchor if friction else np.zeros(self.edges.dS.shape)
        tangent = K_e is not None
        floor_terms(self._X, np.ascontiguousarray(U, dtype=float), np.ascontiguousarray(U_prev, dtype=float),
                    self.edges.nodes, self.edges.N, self.edges.dS, self.edges.element, self._cols, anchor,
                    c.stiffness_Pa_per_m, c.smoothing_m, friction, c.friction_coefficient, c.stick_slip_m,
                    c.stick_smoothing, gamma, self._drag_per_displacement(dt_s), tangent, R_e,
                    K_e if tangent else np.empty((1, 1, 1)))

    def reference(self, disc, U, U_prev, T_K, dt_s, tangent):
        """:meth:`__call__` in NumPy (the reference the compiled terms are tested against)."""
        edges, cols = self.edges, self._cols
        n_el = len(self.mesh.elements)
        y, ux = self._points(U)
        p, dp_dg = normal_traction(self.contact, y)
        tau, dtau_de, dtau_dp, _ = friction_resistance(self.contact, p, self._elastic_slip(ux, dt_s), dt_s)
        R_e = np.zeros((n_el, self.n_element_dofs))
        fy = -(p * edges.dS) @ edges.N  # (m, 3)
        fx = (tau * edges.dS) @ edges.N
        np.add.at(R_e, (edges.element[:, None], cols + 1), fy)
        np.add.at(R_e, (edges.element[:, None], cols), fx)
        c = self._drag_per_displacement(dt_s)
        if c:
            for comp, du in enumerate(self._point_moves(U, U_prev)):
                np.add.at(R_e, (edges.element[:, None], cols + comp), (c * du * edges.dS) @ edges.N)
        if not tangent:
            return R_e, None
        K_e = np.zeros((n_el, self.n_element_dofs, self.n_element_dofs))
        NN = edges.N[:, :, None] * edges.N[:, None, :]  # (g, 3, 3)
        kyy = -np.einsum("mg,gab->mab", dp_dg * edges.dS, NN)
        kxy = np.einsum("mg,gab->mab", dtau_dp * dp_dg * edges.dS, NN)
        kxx = np.einsum("mg,gab->mab", dtau_de * edges.dS, NN)
        rows, colsb = cols[:, :, None], cols[:, None, :]
        e3 = edges.element[:, None, None]
        np.add.at(K_e, (e3, rows + 1, colsb + 1), kyy)
        np.add.at(K_e, (e3, rows, colsb + 1), kxy)
        np.add.at(K_e, (e3, rows, colsb), kxx)
        if c:
            kd = np.einsum("mg,gab->mab", c * edges.dS, NN)
            for comp in range(2):
                np.add.at(K_e, (e3, rows + comp, colsb + comp), kd)
        return R_e, K_e

    def balance(self, U: np.ndarray, U_prev: np.ndarray, dt_s: float, applied_force: np.ndarray) -> np.ndarray:
        """``U`` shifted rigidly in x so that friction balances ``applied_force[0]`` (N/m); see
        :func:`rigid_balance_shift` (for Newton's rigid-mode balance, :func:`fea.fem.newton.solve_step`)."""
        if np.isinf(dt_s):
            return U
        from fea.fem.compiled_floor import balance_shift  # deferred: ~0.25 s (numba) (docs/design.md, section 10)

        if self.anchor is None:
            self._elastic_slip(np.zeros(1), dt_s)  # raises: the anchors must be set
        c = self.contact
        # the bath's drag on the surfaces resists a rigid shift too
        shift = balance_shift(self._X, U, U_prev, self.edges.nodes, self.edges.N, self.edges.dS, self.anchor,
                              c.stiffness_Pa_per_m, c.smoothing_m, c.friction_coefficient, c.stick_slip_m,
                              c.stick_smoothing, 1.0 / (c.drag_velocity_m_s * dt_s), c.bath_drag_Pa_s_per_m / dt_s,
                              float(applied_force[0]))
        V = U.copy()
        V[0: 2 * self.mesh.n_nodes: 2] += shift
        return V

    def balance_reference(self, U: np.ndarray, U_prev: np.ndarray, dt_s: float,
                          applied_force: np.ndarray) -> np.ndarray:
        """:meth:`balance` through NumPy and :func:`rigid_balance_shift` (the reference the compiled
        :func:`fea.fem.compiled_floor.balance_shift` is tested against)."""
        if np.isinf(dt_s):
            return U
        from fea.fem.compiled_floor import floor_points  # deferred: ~0.25 s (numba) (docs/design.md, section 10)

        _, ux, dux, p = floor_points(self._X, np.ascontiguousarray(U, dtype=float),
                                     np.ascontiguousarray(U_prev, dtype=float), self.edges.nodes, self.edges.N,
                                     self.contact.stiffness_Pa_per_m, self.contact.smoothing_m)
        drag, c = None, self._drag_per_displacement(dt_s)
        if c:
            drag = (c * float((dux * self.edges.dS).sum()), c * float(self.edges.dS.sum()))
        shift = rigid_balance_shift(self.contact, p.ravel(), self._elastic_slip(ux, dt_s).ravel(),
                                    self.edges.dS.ravel(), dt_s, float(applied_force[0]), drag)
        V = U.copy()
        V[0: 2 * self.mesh.n_nodes: 2] += shift
        return V

    def statistics(self, U: np.ndarray, dt_s: float, edge_groups: np.ndarray | None = None,
                   n_groups: int = 0) -> dict:
        """Contact length, sliding fraction and net floor forces of the step of ``dt_s`` ending at ``U``
        (call before :meth:`accept`).

        Parameters
        ----------
        U : (n_dof,) array
        dt_s : float
            The step's length (s).
        edge_groups : (m,) int array, optional
            A label in ``[0, n_groups)`` per outer edge (``self.edges``), e.g. the body segment of
            its element: the statistics are then given per group as well.
        n_groups : int

        Returns
        -------
        dict
            ``contact_length_m`` (reference length where ``p`` exceeds 1 % of its
            largest value), ``sliding_fraction`` (the part of it at the friction
            limit, where the return mapping slips), ``normal_force_N_per_m`` and
            ``friction_force_N_per_m`` (on the body, per unit width). With
            ``edge_groups``, ``groups`` holds one such dict per group (the 1 %
            threshold is the whole floor's).
        """
        y, ux = self._points(U)
        p, _ = normal_traction(self.contact, y)
        tau, _, _, move = friction_resistance(self.contact, p, self._elastic_slip(ux, dt_s), dt_s)
        touching = p > 0.01 * max(float(p.max()), 1e-300)
        sliding = touching & (move != 0)
        stats = _contact_summary(self.edges.dS, p, tau, touching, sliding)
        if edge_groups is not None:
            edge_groups = np.asarray(edge_groups)
            if edge_groups.shape != (len(self.edges.dS),):
                raise ValueError(f"edge_groups has shape {edge_groups.shape}; expected ({len(self.edges.dS)},), "
                                 "one label per outer edge")
            stats["groups"] = [_contact_summary(self.edges.dS, p, tau, touching & (edge_groups == g)[:, None],
                                                sliding & (edge_groups == g)[:, None], (edge_groups == g)[:, None])
                               for g in range(n_groups)]
        return stats


def _contact_summary(dS: np.ndarray, p: np.ndarray, tau: np.ndarray, touching: np.ndarray, sliding: np.ndarray,
                     within: np.ndarray | bool = True) -> dict:
    """:meth:`FloorKernel.statistics`'s figures over the points ``within`` (all (m, g) arrays, or a mask)."""
    length = float((dS * touching).sum())
    return {"contact_length_m": length,
            "sliding_fraction": float((dS * sliding).sum()) / length if length else 0.0,
            "normal_force_N_per_m": float((p * dS * within).sum()),
            "friction_force_N_per_m": -float((tau * dS * within).sum())}


def floor_kernel(mesh: Mesh, contact: FloorContact, n_element_dofs: int) -> FloorKernel:
    """The floor of ``mesh``'s outer boundary as a form kernel (:class:`FloorKernel`)."""
    return FloorKernel(mesh, contact, n_element_dofs)


def rigid_balance_shift(contact: FloorContact, p: np.ndarray, elastic_slip: np.ndarray, weight_m: np.ndarray,
                        dt_s: float, pull_N_per_m: float, drag: tuple[float, float] | None = None) -> float:
    """The horizontal rigid translation (m) after which the floor's friction balances the applied pull.

    A rigid translation of the whole body leaves the bulk residual unchanged
    (its internal forces sum to zero and the dead load does not move), so the
    sum of the residual's x rows is the floor's net resistance less the pull,
    and under a horizontal translation ``dx`` it depends on ``dx`` alone,
    through the elastic slips of the contact points. It is increasing in
    ``dx`` (every point's resistance increases with its slip), so the balance
    has one root, found by a safeguarded Newton method.

    This is the nonlinearity Newton handles worst: where the contact points
    slide, the body's horizontal rigid mode is held only by the drag, whose
    stiffness ``p / (v_d dt)`` is tiny, and a Newton correction can translate
    the body by tens of micrometres. (The vertical balance, a rigid lift that
    makes the normal force carry the weight, is not made: it lifts the body
    onto the deepest points of an iterate, a load distribution Newton then
    has to undo, and on the crawler's hardest steps it made Newton fail
    where it converged without it.)

    Parameters
    ----------
    contact : FloorContact
    p, elastic_slip, weight_m : ndarray, shape (k,)
        Normal traction (Pa), trial elastic slip (m) and quadrature weight (m)
        of every contact point.
    dt_s : float
        Step, s (``inf``: no friction, no shift).
    pull_N_per_m : float
        Net applied horizontal force on the body, N per m of width.
    drag : (float, float), optional
        A further resistance linear in the shift, ``F + k dx`` (N/m and
        N/m^2): the bath's drag on the surfaces.

    Returns
    -------
    float
    """
    if np.isinf(dt_s):
        return 0.0
    touching = p > 0  # the others (most: the softplus underflows off the floor) resist nothing
    p, elastic_slip, weight_m = p[touching], elastic_slip[touching], weight_m[touching]
    if not p.size:
        return 0.0
    mu, s_e = contact.friction_coefficient, contact.stick_slip_m
    beta = 1.0 / (contact.drag_velocity_m_s * dt_s)
    # every point resists at least p mu gamma / s_e per unit elastic slip (the slip branch's slope)
    floor_stiffness = float(weight_m @ p) * mu * beta / (mu + beta * s_e)
    if not floor_stiffness > 0:
        return 0.0

    from fea.fem.compiled_floor import balance_root  # deferred: ~0.25 s (numba) (docs/design.md, section 10)

    gamma = beta * s_e / (mu + beta * s_e)
    p, elastic_slip, weight_m = (np.ascontiguousarray(a, dtype=float) for a in (p, elastic_slip, weight_m))
    drag_force, drag_stiffness = (0.0, 0.0) if drag is None else (float(drag[0]), float(drag[1]))
    # bracket: below -max(e) every point resists backwards, above -min(e) forwards; the pull and the drag widen it;
    # then a safeguarded Newton method (compiled)
    return float(balance_root(p, elastic_slip, weight_m, mu, s_e, contact.stick_smoothing, gamma, float(pull_N_per_m),
                              floor_stiffness, drag is not None, drag_force, drag_stiffness))


