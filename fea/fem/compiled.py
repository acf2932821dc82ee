"""The gel's bulk element terms compiled with numba: the same residual and tangent as ``assembly.gel_kernel``;
and the floor's net friction under a rigid shift (:func:`net_friction`, for ``contact.rigid_balance_shift``).

:func:`gel_kernel_compiled` loops over elements and quadrature points in
machine code; the NumPy kernel spends most of its time in the overhead of
about a hundred small array operations per call (128 elements x 9 points on
the default bilayer). Both implement the weak form documented in
:mod:`fea.fem.assembly`; ``tests/fea/fem/test_compiled.py`` checks that they
agree to round-off on random states, for both kinematics and both mixing
forms, with and without the volume viscosity, and the finite-difference
tangent tests run on the default (compiled) path.

numba is a pip dependency (wheels for Linux, macOS and Windows). The
compiled functions are cached on disk (``cache=True``), so only the first
run on a machine pays the compilation (about 10 s).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["gel_kernel_compiled", "net_friction", "floor_points", "floor_terms", "balance_root"]


@njit(cache=True)
def _mixing(J, phi0, chi, scale):
    phi = phi0 / J
    Pi = scale * (np.log1p(-phi) + phi + chi * phi * phi)
    dPi = scale * (-phi / J) * (-1.0 / (1.0 - phi) + 1.0 + 2.0 * chi * phi)
    return Pi, dPi


@njit(cache=True)
def _project(values, N1, dV, M_inv, out, rhs, coef):
    """Element-wise L2 projection onto Q1 of ``values`` at the quadrature points, evaluated there, into ``out``
    (``rhs`` and ``coef``: work arrays of 4)."""
    rhs[:] = 0.0
    for q in range(len(values)):
        for a in range(4):
            rhs[a] += N1[q, a] * values[q] * dV[q]
    np.dot(M_inv, rhs, coef)
    for q in range(len(values)):
        s = 0.0
        for a in range(4):
            s += N1[q, a] * coef[a]
        out[q] = s


@njit(cache=True)
def _kernel(dN2, N1, dN1, dV, M_inv, u_e, u_prev_e, mu_e, lam, lam_prev, G_e, phi0_e, chi_e, D_e, eta_e,
            T_K, rate, omega, r_gas, projected, gps, tangent, R_e, K_e):
    n_el, n_q = dV.shape
    n_u = 18 + gps
    n_e = n_u + 4
    scale = r_gas * T_K / omega
    F = np.empty((n_q, 4))
    Fp = np.empty(4)
    dPi_bar = np.empty(n_q)
    Bgv = np.empty(2)
    Fgv = np.empty(2)
    Finv = np.empty((n_q, 2, 2))
    J = np.empty(n_q)
    J2 = np.empty(n_q)
    J_prev = np.empty(n_q)
    J_bar = np.empty(n_q)
    Pi = np.empty(n_q)
    dPi = np.empty(n_q)
    JgB = np.empty((n_q, n_u))
    dJbar = np.empty((n_q, n_u))
    P = np.empty(5)
    g = np.empty(5)
    f = np.empty(5)
    A = np.empty((5, 5))
    S = np.zeros((5, 5))
    dflux = np.empty((2, 4))
    coupling = np.empty((4, 4))
    rhs4 = np.empty(4)
    coef4 = np.empty(4)
    Pi_raw = np.empty(n_q)
    W = np.empty((4, n_u))
    H = np.empty((4, 4))
    MW = np.empty((4, n_u))
    HMW = np.empty((4, n_u))
    for e in range(n_el):
        G, phi0, chi, D, eta = G_e[e], phi0_e[e], chi_e[e], D_e[e], eta_e[e]
        visc = eta * rate
        for q in range(n_q):
            # F_iJ = delta_iJ + sum_n dN_n/dX_J u_(2n+i): B's nonzeros, in B's order (the same sums)
            for i in range(2):
                for Jj in range(2):
                    s = 0.0
                    sp = 0.0
                    for n in range(9):
                        s += dN2[e, q, n, Jj] * u_e[e, 2 * n + i]
                        sp += dN2[e, q, n, Jj] * u_prev_e[e, 2 * n + i]
                    F[q, 2 * i + Jj] = s
                    Fp[2 * i + Jj] = sp
            F[q, 0] += 1.0
            F[q, 3] += 1.0
            Fp[0] += 1.0
            Fp[3] += 1.0
            J_prev[q] = (Fp[0] * Fp[3] - Fp[1] * Fp[2]) * lam_prev
            det = F[q, 0] * F[q, 3] - F[q, 1] * F[q, 2]
            J2[q] = det
            J[q] = det * lam
            Finv[q, 0, 0] = F[q, 3] / det
            Finv[q, 0, 1] = -F[q, 1] / det
            Finv[q, 1, 0] = -F[q, 2] / det
            Finv[q, 1, 1] = F[q, 0] / det
        # the mixing energy sees J, or its element-wise Q1 projection
        if projected:
            _project(J, N1, dV[e], M_inv[e], J_bar, rhs4, coef4)
        else:
            for q in range(n_q):
                J_bar[q] = J[q]
        for q in range(n_q):
            if J_bar[q] <= phi0 or J[q] <= 0.0:
                return e  # inadmissible: the caller raises
        for q in range(n_q):
            Pi[q], dPi[q] = _mixing(J_bar[q], phi0, chi, scale)
        if projected:
            dPi_bar[:] = dPi
            Pi_raw[:] = Pi
            _project(Pi_raw, N1, dV[e], M_inv[e], Pi, rhs4, coef4)
            dPi[:] = 0.0
        for a in range(n_e):
            R_e[e, a] = 0.0
            if tangent:
                for b in range(n_e):
                    K_e[e, a, b] = 0.0
        for q in range(n_q):
            w = dV[e, q]
            mu = 0.0
            gm0 = 0.0
            gm1 = 0.0
            for a in range(4):
                mu += N1[q, a] * mu_e[e, a]
                gm0 += dN1[e, q, a, 0] * mu_e[e, a]
                gm1 += dN1[e, q, a, 1] * mu_e[e, a]
            Pi_eff = Pi[q] + visc * (J[q] - J_prev[q])
            dPi_eff = dPi[q] + visc
            p = J[q] * (Pi_eff - mu / omega)
            for c in range(4):
                f[c] = F[q, c]
            f[4] = lam
            # g = (F^-T flattened, 1 / lam): (F^-T)_iJ = Finv_Ji
            g[0] = Finv[q, 0, 0]
            g[1] = Finv[q, 1, 0]
            g[2] = Finv[q, 0, 1]
            g[3] = Finv[q, 1, 1]
            g[4] = 1.0 / lam
            for c in range(5):
                P[c] = G * (f[c] - g[c]) + p * g[c]
            C = (J[q] - phi0) / omega
            C_prev = (J_prev[q] - phi0) / omega
            mob = D * (J_bar[q] - phi0) / (omega * r_gas * T_K)
            # B_cg = F^-1 F^-T
            b00 = Finv[q, 0, 0] * Finv[q, 0, 0] + Finv[q, 0, 1] * Finv[q, 0, 1]
            b01 = Finv[q, 0, 0] * Finv[q, 1, 0] + Finv[q, 0, 1] * Finv[q, 1, 1]
            b11 = Finv[q, 1, 0] * Finv[q, 1, 0] + Finv[q, 1, 1] * Finv[q, 1, 1]
            Bg0 = b00 * gm0 + b01 * gm1
            Bg1 = b01 * gm0 + b11 * gm1
            fl0 = mob * Bg0
            fl1 = mob * Bg1
            for n in range(9):
                for i in range(2):
                    R_e[e, 2 * n + i] += (dN2[e, q, n, 0] * P[2 * i] + dN2[e, q, n, 1] * P[2 * i + 1]) * w
            if gps:
                R_e[e, 18] += P[4] * w
            for a in range(4):
                R_e[e, n_u + a] += (rate * (C - C_prev) * N1[q, a] + dN1[e, q, a, 0] * fl0
                                    + dN1[e, q, a, 1] * fl1) * w
            if not tangent:
                continue
            # A = G I + (G - p) S + J dp/dJ g g^T
            for i in range(2):
                for Jj in range(2):
                    for k in range(2):
                        for L in range(2):
                            # S_iJkL = (F^-T)_iL (F^-T)_kJ = Finv_Li Finv_Jk
                            S[2 * i + Jj, 2 * k + L] = Finv[q, L, i] * Finv[q, Jj, k]
            S[4, 4] = 1.0 / (lam * lam)
            dp_dJ = Pi_eff - mu / omega + J[q] * dPi_eff
            for c in range(5):
                for d in range(5):
                    A[c, d] = (G - p) * S[c, d] + dp_dJ * J[q] * g[c] * g[d]
                A[c, c] += G
            # u-u: B^T A B, with B's structure d(F_iJ)/d(u_(2n+k)) = delta_ik dN_n/dX_J (half of B is zero)
            for i in range(2):
                for k in range(2):
                    for m in range(9):
                        t0 = (A[2 * i, 2 * k] * dN2[e, q, m, 0] + A[2 * i, 2 * k + 1] * dN2[e, q, m, 1]) * w
                        t1 = (A[2 * i + 1, 2 * k] * dN2[e, q, m, 0] + A[2 * i + 1, 2 * k + 1] * dN2[e, q, m, 1]) * w
                        for n in range(9):
                            K_e[e, 2 * n + i, 2 * m + k] += dN2[e, q, n, 0] * t0 + dN2[e, q, n, 1] * t1
            # u-mu and mu-u; dP/dmu = -(J / Omega) g, dC/df = (J / Omega) g
            Jo = J[q] / omega
            for a in range(18):
                n, i = a // 2, a % 2
                s = dN2[e, q, n, 0] * g[2 * i] + dN2[e, q, n, 1] * g[2 * i + 1]
                for b in range(4):
                    K_e[e, a, n_u + b] += -Jo * s * N1[q, b] * w
            # d(flux_J)/dF_kL = -mob (F^-1_Jk (B_cg g)_L + B_cg_JL (F^-T g)_k)
            Fg0 = Finv[q, 0, 0] * gm0 + Finv[q, 1, 0] * gm1
            Fg1 = Finv[q, 0, 1] * gm0 + Finv[q, 1, 1] * gm1
            Bgv[0] = Bg0
            Bgv[1] = Bg1
            Fgv[0] = Fg0
            Fgv[1] = Fg1
            for Jj in range(2):
                for k in range(2):
                    for L in range(2):
                        bJL = b00 if (Jj == 0 and L == 0) else (b11 if (Jj == 1 and L == 1) else b01)
                        dflux[Jj, 2 * k + L] = -mob * (Finv[q, Jj, k] * Bgv[L] + bJL * Fgv[k])
            for a in range(4):
                for c in range(4):
                    coupling[a, c] = (rate * N1[q, a] * Jo * g[c] + dN1[e, q, a, 0] * dflux[0, c]
                                      + dN1[e, q, a, 1] * dflux[1, c]) * w
            for a in range(4):
                for b in range(18):
                    n, i = b // 2, b % 2
                    K_e[e, n_u + a, b] += coupling[a, 2 * i] * dN2[e, q, n, 0] + coupling[a, 2 * i + 1] * dN2[e, q, n, 1]
            # mu-mu: dN1 . (mob B_cg) dN1
            for a in range(4):
                xa0 = mob * (b00 * dN1[e, q, a, 0] + b01 * dN1[e, q, a, 1])
                xa1 = mob * (b01 * dN1[e, q, a, 0] + b11 * dN1[e, q, a, 1])
                for b in range(4):
                    K_e[e, n_u + a, n_u + b] += (xa0 * dN1[e, q, b, 0] + xa1 * dN1[e, q, b, 1]) * w
            if gps:
                for a in range(18):
                    n, i = a // 2, a % 2
                    s = dN2[e, q, n, 0] * A[2 * i, 4] + dN2[e, q, n, 1] * A[2 * i + 1, 4]
                    t = A[4, 2 * i] * dN2[e, q, n, 0] + A[4, 2 * i + 1] * dN2[e, q, n, 1]
                    K_e[e, a, 18] += s * w
                    K_e[e, 18, a] += t * w
                K_e[e, 18, 18] += A[4, 4] * w
                for b in range(4):
                    K_e[e, 18, n_u + b] += -Jo * g[4] * N1[q, b] * w
                    K_e[e, n_u + b, 18] += rate * Jo * g[4] * N1[q, b] * w
            # dJ/du_e (and dJ/dstretch = det F)
            for a in range(18):
                n, i = a // 2, a % 2
                JgB[q, a] = J[q] * (g[2 * i] * dN2[e, q, n, 0] + g[2 * i + 1] * dN2[e, q, n, 1])
            if gps:
                JgB[q, 18] = J2[q]
        if not tangent:
            continue
        if projected:
            # K_uu += W^T M^-1 H M^-1 W with W = int N1 dJ/du dV, H = int N1 dPi(J_bar) N1 dV
            W[:, :] = 0.0
            H[:, :] = 0.0
            for q in range(n_q):
                for a in range(4):
                    for b in range(n_u):
                        W[a, b] += N1[q, a] * JgB[q, b] * dV[e, q]
                    for b in range(4):
                        H[a, b] += N1[q, a] * dPi_bar[q] * N1[q, b] * dV[e, q]
            np.dot(M_inv[e], W, MW)
            np.dot(H, MW, HMW)
            for a in range(n_u):
                for b in range(n_u):
                    s = 0.0
                    for c in range(4):
                        s += MW[c, a] * HMW[c, b]
                    K_e[e, a, b] += s
            for q in range(n_q):
                for b in range(n_u):
                    s = 0.0
                    for a in range(4):
                        s += N1[q, a] * MW[a, b]
                    dJbar[q, b] = s
        else:
            for q in range(n_q):
                for b in range(n_u):
                    dJbar[q, b] = JgB[q, b]
        # the mobility follows the content C_bar = (J_bar - phi0) / Omega
        dmob = D / (r_gas * T_K) / omega
        for q in range(n_q):
            gm0 = 0.0
            gm1 = 0.0
            for a in range(4):
                gm0 += dN1[e, q, a, 0] * mu_e[e, a]
                gm1 += dN1[e, q, a, 1] * mu_e[e, a]
            b00 = Finv[q, 0, 0] * Finv[q, 0, 0] + Finv[q, 0, 1] * Finv[q, 0, 1]
            b01 = Finv[q, 0, 0] * Finv[q, 1, 0] + Finv[q, 0, 1] * Finv[q, 1, 1]
            b11 = Finv[q, 1, 0] * Finv[q, 1, 0] + Finv[q, 1, 1] * Finv[q, 1, 1]
            Bg0 = b00 * gm0 + b01 * gm1
            Bg1 = b01 * gm0 + b11 * gm1
            for a in range(4):
                x = (dN1[e, q, a, 0] * Bg0 + dN1[e, q, a, 1] * Bg1) * dV[e, q] * dmob
                for b in range(n_u):
                    K_e[e, n_u + a, b] += x * dJbar[q, b]
    return -1


def gel_kernel_compiled(disc, U: np.ndarray, U_prev: np.ndarray, T_K: float, dt_s: float,
                        tangent: bool) -> tuple[np.ndarray, np.ndarray | None]:
    """Compiled :func:`fea.fem.assembly.gel_kernel`: element residuals (e, n_e) and matrices (e, n_e, n_e)."""
    from fea.fem import material as gel

    dofs = disc.dofs
    e, q = disc.dV.shape
    n_e = disc.elem_dofs.shape[1]
    per_element = _material_arrays(disc, T_K)
    rate = 0.0 if np.isinf(dt_s) else 1.0 / dt_s
    R_e = np.empty((e, n_e))
    K_e = np.empty((e, n_e, n_e)) if tangent else np.empty((1, 1, 1))
    bad = _kernel(disc.dN2, disc.N1, disc.dN1, disc.dV, disc.M1_inv, np.ascontiguousarray(U[disc.u_dofs]),
                  np.ascontiguousarray(U_prev[disc.u_dofs]), np.ascontiguousarray(U[disc.mu_dofs]),
                  dofs.stretch_z(U), dofs.stretch_z(U_prev), *per_element, float(T_K), rate, gel.OMEGA, gel.R_GAS,
                  disc.mixing == "projected", dofs.stretch is not None, tangent, R_e, K_e)
    if bad >= 0:
        layer = disc.layers[int(disc.mesh.layer[bad])]
        what = "projected J" if disc.mixing == "projected" else "J"
        raise ValueError(f"{layer.name}: {what} in element {bad} is at or below the polymer fraction "
                         f"phi0 = {layer.phi0:.6f}; the gel cannot lose more solvent than it holds")
    return R_e, (K_e if tangent else None)


def _material_arrays(disc, T_K: float) -> tuple:
    """Shear modulus, phi0, chi(T), D(T) and volume viscosity of every element, shape (e,) each."""
    last = disc.memo.get("material")
    if last is not None and last[0] == T_K:  # Newton assembles many times at one temperature
        return last[1]
    tags = disc.mesh.layer
    table = np.array([[layer.shear_modulus_Pa, layer.phi0, float(layer.chi(T_K)), float(layer.diffusivity(T_K)),
                       layer.volume_viscosity_Pa_s] for layer in disc.layers])
    arrays = tuple(np.ascontiguousarray(table[tags, k]) for k in range(5))
    disc.memo["material"] = (T_K, arrays)
    return arrays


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
