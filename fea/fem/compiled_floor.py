"""The floor's contact terms compiled with numba: the contact points, their penalty and friction terms,
and the net friction under a rigid shift with the shift that balances it (``contact.rigid_balance_shift``).

Each function is the compiled twin of a NumPy path in :mod:`fea.fem.contact`, which the tests
(``tests/fea/fem/test_contact.py``) compare it with; the compiled functions are cached on disk.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["net_friction", "floor_points", "floor_terms", "balance_root", "balance_shift"]


@njit(cache=True)
def _friction_branch(x, d, gamma):
    """The friction law's resistance per unit ``mu_k p`` and its slope at ``x = |e| / s_e``: stick, the rounded
    transition of half-width ``d``, slip with relative slope ``gamma`` (:func:`fea.fem.contact.friction_resistance`)."""
    if x <= 1.0 - d:
        return x, 1.0
    if x >= 1.0 + d:
        return 1.0 + gamma * (x - 1.0), gamma
    q = x - 1.0 + d
    return x - q * q * (1.0 - gamma) / (4.0 * d), 1.0 - q * (1.0 - gamma) / (2.0 * d)


@njit(cache=True)
def net_friction(p, elastic_slip, weight, shift, mu, s_e, d, gamma):
    """``sum w tau`` and its derivative in a rigid shift: :func:`fea.fem.contact.friction_resistance` at
    the elastic slips ``elastic_slip + shift``, summed with the weights (one loop, no temporaries; the
    balance's root finder calls it about ten times per Newton iterate).

    Parameters
    ----------
    p, elastic_slip, weight : ndarray, shape (k,)
        Normal traction (Pa), trial elastic slip (m) and quadrature weight (m) of every contact point.
    shift : float
        The rigid shift, m.
    mu, s_e, d, gamma : float
        The friction coefficient, the stick slip (m), the rounded transition's half width and the slip
        branch's relative slope (``contact.friction_resistance``).

    Returns
    -------
    force, stiffness : float
        N/m and N/m^2 (per unit width).
    """
    force = 0.0
    stiffness = 0.0
    for i in range(p.size):
        e = elastic_slip[i] + shift
        x = abs(e) / s_e
        f, f_x = _friction_branch(x, d, gamma)
        sign = 1.0 if e > 0 else (-1.0 if e < 0 else 0.0)
        force += weight[i] * p[i] * sign * mu * f
        stiffness += weight[i] * p[i] * mu * f_x / s_e
    return force, stiffness


@njit(cache=True)
def _softplus(z):
    return z + np.log1p(np.exp(-z)) if z > 0.0 else np.log1p(np.exp(z))


@njit(cache=True)
def floor_points(X, U, U_prev, nodes, N, k_n, g_s):
    """Height, x displacement, x move over the step and normal traction of every contact point, (m, g) each.

    ``X`` (m, 3, 2) are the reference coordinates of the outer edges' nodes
    ``nodes`` (m, 3), ``N`` (g, 3) the edge functions at the points; the
    traction is :func:`fea.fem.contact.normal_traction`'s softplus penalty.
    """
    m, g = nodes.shape[0], N.shape[0]
    y = np.empty((m, g))
    ux = np.empty((m, g))
    dux = np.empty((m, g))
    p = np.empty((m, g))
    for i in range(m):
        for k in range(g):
            yy = 0.0
            xx = 0.0
            dx = 0.0
            for a in range(3):
                n = nodes[i, a]
                yy += N[k, a] * (X[i, a, 1] + U[2 * n + 1])
                xx += N[k, a] * U[2 * n]
                dx += N[k, a] * (U[2 * n] - U_prev[2 * n])
            y[i, k] = yy
            ux[i, k] = xx
            dux[i, k] = dx
            p[i, k] = k_n * g_s * _softplus(-yy / g_s)
    return y, ux, dux, p


@njit(cache=True)
def floor_terms(X, U, U_prev, nodes, N, dS, element, cols, anchor, k_n, g_s, friction, mu, s_e, d, gamma, c_drag,
                tangent, R_e, K_e):
    """Add the floor's residual and tangent (:meth:`fea.fem.contact.FloorKernel.__call__`) into ``R_e``, ``K_e``.

    ``element`` (m,) owns each outer edge, ``cols`` (m, 3) are the x entries
    of its nodes in the element layout, ``anchor`` (m, g) the friction
    anchors (m), ``dS`` (m, g) the points' reference length weights (m).
    Without ``friction`` (a drained solve) the tangential terms vanish;
    ``gamma`` is the slip branch's relative slope and ``c_drag`` the bath's
    drag per unit move (Pa/m).
    """
    m, g = nodes.shape[0], N.shape[0]
    for i in range(m):
        e = element[i]
        for k in range(g):
            yy = 0.0
            xx = 0.0
            dx = 0.0
            dy = 0.0
            for a in range(3):
                n = nodes[i, a]
                yy += N[k, a] * (X[i, a, 1] + U[2 * n + 1])
                xx += N[k, a] * U[2 * n]
                dx += N[k, a] * (U[2 * n] - U_prev[2 * n])
                dy += N[k, a] * (U[2 * n + 1] - U_prev[2 * n + 1])
            z = -yy / g_s
            p = k_n * g_s * _softplus(z)
            dp_dg = -k_n * 0.5 * (1.0 + np.tanh(0.5 * z))
            tau = 0.0
            dtau_de = 0.0
            dtau_dp = 0.0
            if friction:
                slip = xx - anchor[i, k]
                x = abs(slip) / s_e
                f, f_x = _friction_branch(x, d, gamma)
                sign = 1.0 if slip > 0 else (-1.0 if slip < 0 else 0.0)
                dtau_dp = sign * mu * f
                tau = p * dtau_dp
                dtau_de = p * mu * f_x / s_e
            w = dS[i, k]
            for a in range(3):
                ca = cols[i, a]
                Na = N[k, a] * w
                R_e[e, ca + 1] += -p * Na + c_drag * dy * Na
                R_e[e, ca] += tau * Na + c_drag * dx * Na
                if tangent:
                    for b in range(3):
                        cb = cols[i, b]
                        NN = Na * N[k, b]
                        K_e[e, ca + 1, cb + 1] += (c_drag - dp_dg) * NN
                        K_e[e, ca, cb + 1] += dtau_dp * dp_dg * NN
                        K_e[e, ca, cb] += (dtau_de + c_drag) * NN


@njit(cache=True)
def _balance_excess(p, elastic_slip, weight, dx, mu, s_e, d, gamma, pull, drag_force, drag_stiffness):
    force, stiffness = net_friction(p, elastic_slip, weight, dx, mu, s_e, d, gamma)
    return force - pull + drag_force + drag_stiffness * dx, stiffness + drag_stiffness


@njit(cache=True)
def balance_root(p, elastic_slip, weight, mu, s_e, d, gamma, pull, floor_stiffness, has_drag, drag_force,
                 drag_stiffness):
    """The rigid shift (m) at which friction and drag balance ``pull`` (:func:`fea.fem.contact.rigid_balance_shift`).

    The net resistance is increasing in the shift: bracket the root (widened
    by the drag's share), then Newton's steps inside the bracket, bisection
    otherwise. Arrays of shape (k,) for the touching points only.
    """
    extra = abs(pull) / floor_stiffness
    scale = np.abs(elastic_slip).max() + extra
    lo, hi = -elastic_slip.max() - extra, -elastic_slip.min() + extra
    if has_drag:
        width = max(hi - lo, s_e)  # the drag moves the root: widen the bracket until it holds it
        while _balance_excess(p, elastic_slip, weight, lo, mu, s_e, d, gamma, pull, drag_force, drag_stiffness)[0] > 0:
            lo, width = lo - width, 2.0 * width
        while _balance_excess(p, elastic_slip, weight, hi, mu, s_e, d, gamma, pull, drag_force, drag_stiffness)[0] < 0:
            hi, width = hi + width, 2.0 * width
        scale = max(scale, hi - lo)
    tol = 1e-12 * max(scale, 1e-12)
    x = 0.5 * (lo + hi)
    for _ in range(200):
        value, slope = _balance_excess(p, elastic_slip, weight, x, mu, s_e, d, gamma, pull, drag_force, drag_stiffness)
        if value > 0:
            hi = x
        else:
            lo = x
        step = value / slope if slope > 0 else np.inf
        if abs(step) <= tol:
            return x - step
        trial = x - step
        x = trial if lo < trial < hi else 0.5 * (lo + hi)
        if hi - lo <= tol:
            return x
    return x


@njit(cache=True)
def balance_shift(X, U, U_prev, nodes, N, dS, anchor, k_n, g_s, mu, s_e, d, beta, c_drag, pull):
    """The rigid x shift (m) of :meth:`fea.fem.contact.FloorKernel.balance`, in one compiled call.

    :func:`floor_points` and :func:`fea.fem.contact.rigid_balance_shift` fused
    (the same law and root finder, without the temporaries and the Python
    calls around them: Newton re-balances every iterate). ``anchor`` (m, g)
    are the friction anchors (m), ``beta`` is ``1 / (v_d dt)`` (1/m) and
    ``c_drag`` the bath's drag per unit move (Pa/m; 0 for none). The sums run
    in point order, so the result agrees with the NumPy path to round-off.
    """
    m, g = nodes.shape[0], N.shape[0]
    _, ux, dux, traction = floor_points(X, U, U_prev, nodes, N, k_n, g_s)
    count = 0
    p = np.empty(m * g)
    slip = np.empty(m * g)
    weight = np.empty(m * g)
    drag_move = 0.0
    drag_length = 0.0
    for i in range(m):
        for k in range(g):
            drag_move += dux[i, k] * dS[i, k]
            drag_length += dS[i, k]
            if traction[i, k] > 0.0:  # the others (the softplus underflows off the floor) resist nothing
                p[count] = traction[i, k]
                slip[count] = ux[i, k] - anchor[i, k]
                weight[count] = dS[i, k]
                count += 1
    if count == 0:
        return 0.0
    p, slip, weight = p[:count], slip[:count], weight[:count]
    floor_stiffness = 0.0
    for j in range(count):
        floor_stiffness += weight[j] * p[j]
    floor_stiffness *= mu * beta / (mu + beta * s_e)
    if not floor_stiffness > 0.0:
        return 0.0
    gamma = beta * s_e / (mu + beta * s_e)
    has_drag = c_drag != 0.0
    return balance_root(p, slip, weight, mu, s_e, d, gamma, pull, floor_stiffness, has_drag,
                        c_drag * drag_move if has_drag else 0.0, c_drag * drag_length if has_drag else 0.0)
