"""The floor's contact law: smoothed penalty contact and elastoplastic Coulomb friction, pointwise.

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

__all__ = ["LOBATTO", "FloorContact", "normal_traction", "friction_resistance"]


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
