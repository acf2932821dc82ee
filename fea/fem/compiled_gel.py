"""The gel's bulk element terms compiled with numba: the same residual and tangent as ``assembly.gel_kernel``.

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

from fea.fem import material as gel

__all__ = ["gel_kernel_compiled"]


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
