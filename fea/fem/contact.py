"""A rigid flat floor: smoothed penalty contact and elastoplastic Coulomb friction, as a form kernel.

The floor is ``y = 0``. On every outer boundary edge of the body, at its three
nodes (3-point Gauss-Lobatto, Simpson's weights, reference length ``dS``), with
the gap ``g = y`` (the current height)::

    normal traction      p(g) = k_n g_s softplus(-g / g_s)            (>= 0, pushes up)

The softplus is a C-infinity penalty: it equals ``k_n (-g)`` once the
penetration exceeds a few ``g_s`` and decays like ``exp(-g / g_s)`` above the
floor, so Newton never sees an active-set jump in the normal direction.

Friction is Coulomb's (``mu_k``) in the incremental, elastoplastic form of
a return mapping. Each contact point carries an anchor ``a`` (its x where the
floor holds it, the law's history variable), joined to the point by a stick
spring ``mu_k p / s_e`` in series with a slider. With the trial elastic slip
``e = u_x - a_prev``:

* stick, ``|e| <= s_e``: resistance ``tau = mu_k p e / s_e``, the anchor stays;
* slip: the anchor moves by ``dgamma = mu_k (|e| - s_e) / (mu_k + c s_e)`` in
  the direction of ``e``, with ``c = 1 / (v_d dt)``, and
  ``tau = sign(e) p (mu_k + c dgamma)``.

So ``tau = p g(e)``: the resistance per unit pressure depends on the elastic
slip alone. The traction on the body is ``t = -tau``; the residual gets
``R_u[a, y] -= int p N_a dS`` and ``R_u[a, x] -= int t N_a dS``. A sticking
point is held elastically: its slip stays below ``s_e`` and is recovered
when the load is removed, so it does not creep step after step as a
slip-rate regularisation does (``s_0 r / sqrt(1 - r^2)`` per step, which made
the crawler's displacement depend on the number of steps). ``s_e`` (50 nm by
default, 8e-4 of the crawler's element length; commercial codes default to
5e-3 of it) is the law's regularisation: with a much stiffer stick spring
the stick-slip kink lies far below the size of Newton's corrections, and
Newton cycles between stick and slip. Rate-independent Coulomb friction has
no speed for a pull above ``mu_k p``; the drag ``c`` (a lubricated contact,
proportional to the pressure) supplies it: ``v = v_d (tau / p - mu_k)``, and
``v_d`` must be large enough that ``v / v_d`` is negligible against ``mu_k``
at the speeds of the motion studied. A point above the floor (``p ~ 0``)
transmits nothing and its anchor follows it, so it touches down without a
stored force. With ``dt = inf`` (a drained solve) friction vanishes.

The bath's viscous drag acts on every outer surface: ``t = -c_b (u - u_prev) / dt``
(``c_b`` about water's viscosity over the layers' thickness). Against the
slow crawl it is negligible; its role is the body's rigid modes. A curled
bilayer that stands on one point has no elastic stiffness against tipping
(the dead load gives none), so the quasi-static problem is singular there
and Newton stalls whatever the step; the drag makes the tipping a motion
with a speed, resolved by short steps. The rigid x balance includes it.

The stick-slip transition is rounded (:func:`friction_resistance`) so the
tangent is continuous; the kernel's tangent is exact. It is unsymmetric
(friction depends on ``p``). The anchors are the kernel's
state: :meth:`reset` sets them, :meth:`accept` advances them after an
accepted step. The floor does not change the solvent problem: the contact
surface is in the bath (``mu = 0``) like every other outer surface.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fea.fem.mesh import Mesh

__all__ = ["LOBATTO", "FloorContact", "FloorKernel", "floor_kernel", "normal_traction", "friction_resistance",
           "rigid_balance_shift"]

#: Element edges as (corner, mid-side, corner) positions in the element, counter-clockwise (fea.fem.mesh).
_EDGES = np.array([[0, 4, 1], [1, 5, 2], [2, 6, 3], [3, 7, 0]])
def _gauss_lobatto(n: int) -> tuple[np.ndarray, np.ndarray]:
    """``n``-point Gauss-Lobatto rule on [-1, 1]: the ends and the roots of ``P'_{n-1}``, weights
    ``2 / (n (n - 1) P_{n-1}(t)^2)`` (exact for polynomials of degree ``2 n - 3``)."""
    legendre = np.polynomial.legendre.Legendre.basis(n - 1)
    t = np.concatenate([[-1.0], np.sort(legendre.deriv().roots().real), [1.0]])
    return t, 2.0 / (n * (n - 1) * legendre(t) ** 2)


#: Gauss-Lobatto points and weights on [-1, 1] by number of points
LOBATTO = {n: _gauss_lobatto(n) for n in (3, 5, 7, 9)}


@dataclass(frozen=True)
class FloorContact:
    """Floor contact and friction parameters (SI).

    Attributes
    ----------
    stiffness_Pa_per_m : float
        Normal penalty ``k_n``: traction per penetration, Pa/m.
    smoothing_m : float
        Softplus width ``g_s``, m.
    friction_coefficient : float
        Kinetic Coulomb coefficient ``mu_k``.
    stick_slip_m : float
        Elastic slip ``s_e`` at the friction limit (the stick spring is
        ``mu_k p / s_e``), m.
    drag_velocity_m_s : float
        Sliding speed ``v_d`` at which the drag equals the normal traction, m/s.
    stick_smoothing : float
        Half-width ``d`` of the rounded stick-slip transition, as a fraction of
        the friction limit (:func:`friction_resistance`).
    bath_drag_Pa_s_per_m : float
        Viscous drag of the bath on every outer surface, ``t = -c_b v``
        (traction per surface velocity, Pa s/m; 0: none).
    points_per_edge : int
        Gauss-Lobatto contact points on each quadratic edge (:data:`LOBATTO`):
        3 (the edge's nodes, Simpson's weights) or 5.
    """

    stiffness_Pa_per_m: float = 1e9
    smoothing_m: float = 1e-10
    friction_coefficient: float = 0.1
    stick_slip_m: float = 5e-8
    drag_velocity_m_s: float = 1e-5
    stick_smoothing: float = 0.1
    bath_drag_Pa_s_per_m: float = 0.0
    points_per_edge: int = 3

    def __post_init__(self) -> None:
        if self.points_per_edge not in LOBATTO:
            raise ValueError(f"floor contact points_per_edge = {self.points_per_edge!r}; expected one of "
                             f"{sorted(LOBATTO)}")
        for key in ("stiffness_Pa_per_m", "smoothing_m", "friction_coefficient", "stick_slip_m", "drag_velocity_m_s"):
            value = getattr(self, key)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"floor contact {key} must be positive and finite, got {value!r}")
        if not (np.isfinite(self.bath_drag_Pa_s_per_m) and self.bath_drag_Pa_s_per_m >= 0):
            raise ValueError(f"floor contact bath_drag_Pa_s_per_m must be >= 0 and finite, "
                             f"got {self.bath_drag_Pa_s_per_m!r}")
        if not 0 < self.stick_smoothing < 1:
            raise ValueError(f"floor contact stick_smoothing must be in (0, 1), got {self.stick_smoothing!r}")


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


def normal_traction(contact: FloorContact, gap: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The penalty ``p(g)`` (Pa, upwards on the body) and ``dp/dg`` at gaps ``gap`` (m)."""
    s = contact.smoothing_m
    z = -gap / s
    p = contact.stiffness_Pa_per_m * s * np.logaddexp(0.0, z)
    dp_dg = -contact.stiffness_Pa_per_m * 0.5 * (1.0 + np.tanh(0.5 * z))  # the logistic function, overflow-free
    return p, dp_dg


def friction_resistance(contact: FloorContact, p: np.ndarray, elastic_slip: np.ndarray, dt_s: float) -> tuple:
    """Return mapping of the friction law (module docstring) at contact points: ``tau = p g(e)``.

    With ``x = |e| / s_e``: stick below ``x = 1 - d``, slip above ``1 + d``,
    and between them the quadratic fillet that joins the two branches with a
    continuous slope (``d`` is ``FloorContact.stick_smoothing``): without it
    Newton can cycle between a point's stick and slip states. In the fillet
    the resistance is at most ``mu_k p d / 4`` below the sharp law.

    Parameters
    ----------
    p : ndarray, shape (k,)
        Normal traction, Pa.
    elastic_slip : ndarray, shape (k,)
        Trial elastic slip ``e = u_x - a_prev``, m.
    dt_s : float
        Step, s (``inf``: no friction).

    Returns
    -------
    tau, dtau_de, dtau_dp, anchor_move : ndarray, shape (k,)
        Resistance (Pa, along +x against a positive slip), its derivatives in
        ``e`` and in ``p``, and the anchor's move (m).
    """
    zero = np.zeros_like(elastic_slip)
    if np.isinf(dt_s):
        return zero, zero, zero, zero
    mu, s_e, d = contact.friction_coefficient, contact.stick_slip_m, contact.stick_smoothing
    beta = 1.0 / (contact.drag_velocity_m_s * dt_s)
    gamma = beta * s_e / (mu + beta * s_e)  # slope of the slip branch against the stick branch's
    x = np.abs(elastic_slip) / s_e
    stick, slip = x <= 1.0 - d, x >= 1.0 + d
    q = x - 1.0 + d
    f = np.where(stick, x, np.where(slip, 1.0 + gamma * (x - 1.0), x - q**2 * (1.0 - gamma) / (4.0 * d)))
    f_x = np.where(stick, 1.0, np.where(slip, gamma, 1.0 - q * (1.0 - gamma) / (2.0 * d)))
    g = np.sign(elastic_slip) * mu * f  # the resistance per unit normal traction
    anchor_move = np.where(stick, 0.0, elastic_slip - g * s_e / mu)  # what is not elastic slip
    return p * g, p * mu * f_x / s_e, g, anchor_move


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
        from fea.fem.compiled_floor import floor_terms  # numba: lazily, like the gel kernel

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
        from fea.fem.compiled_floor import balance_shift  # numba: lazily, like the gel kernel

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
        from fea.fem.compiled_floor import floor_points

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

    def statistics(self, U: np.ndarray, dt_s: float) -> dict:
        """Contact length, sliding fraction and net floor forces of the step of ``dt_s`` ending at ``U``
        (call before :meth:`accept`).

        Returns
        -------
        dict
            ``contact_length_m`` (reference length where ``p`` exceeds 1 % of its
            largest value), ``sliding_fraction`` (the part of it at the friction
            limit, where the return mapping slips), ``normal_force_N_per_m`` and
            ``friction_force_N_per_m`` (on the body, per unit width).
        """
        y, ux = self._points(U)
        p, _ = normal_traction(self.contact, y)
        tau, _, _, move = friction_resistance(self.contact, p, self._elastic_slip(ux, dt_s), dt_s)
        touching = p > 0.01 * max(float(p.max()), 1e-300)
        sliding = touching & (move != 0)
        dS = self.edges.dS
        length = float((dS * touching).sum())
        return {"contact_length_m": length,
                "sliding_fraction": float((dS * sliding).sum()) / length if length else 0.0,
                "normal_force_N_per_m": float((p * dS).sum()),
                "friction_force_N_per_m": -float((tau * dS).sum())}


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

    from fea.fem.compiled_floor import balance_root  # numba: lazily, like the gel kernel

    gamma = beta * s_e / (mu + beta * s_e)
    p, elastic_slip, weight_m = (np.ascontiguousarray(a, dtype=float) for a in (p, elastic_slip, weight_m))
    drag_force, drag_stiffness = (0.0, 0.0) if drag is None else (float(drag[0]), float(drag[1]))
    # bracket: below -max(e) every point resists backwards, above -min(e) forwards; the pull and the drag widen it;
    # then a safeguarded Newton method (compiled)
    return float(balance_root(p, elastic_slip, weight_m, mu, s_e, contact.stick_smoothing, gamma, float(pull_N_per_m),
                              floor_stiffness, drag is not None, drag_force, drag_stiffness))


