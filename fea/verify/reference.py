"""The gel model written out again from docs/design.md, section 5.1, independently of :mod:`fea.fem.material`.

Nothing here imports the solver's material code: the constants are typed in
from the design document, the free energy is written in principal stretches,
stresses and moduli come from it by complex-step and finite differences, and
equilibria come from minimising it. The checks compare the solver with these
values, so a wrong sign, factor or constant in :mod:`fea.fem.material` shows up
as a failed check rather than cancelling out.

Model (per reference volume, as-cured reference at ``T_cure = 323 K``)::

    psi = G/2 (l1^2 + l2^2 + l3^2 - 3 - 2 ln J)
        + (R T / Omega) [(J - phi0) ln(1 - phi0/J) + chi(T) phi0 (1 - phi0/J)]
        - mu (J - phi0) / Omega,                       J = l1 l2 l3

with ``chi(T) = chi_sw + (chi_col - chi_sw) (1 + tanh((T - T_tr)/Delta)) / 2``
and ``phi0`` the polymer fraction at which the cured gel is in equilibrium
with the bath at ``T_cure`` and ``F = I`` (Flory-Huggins:
``ln(1 - phi) + phi + chi phi^2 = 0``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.optimize import brentq, minimize_scalar

__all__ = ["R", "OMEGA", "T_CURE", "RefGel", "REF_PNIPAM", "REF_PAAM", "free_energy", "first_piola_2d",
           "equilibrium_stretch", "drained_moduli", "collective_diffusivity", "from_layer", "laminate_curvature"]

R = 8.314462618  # J/(mol K)
OMEGA = 1.8e-5  # m^3/mol
T_CURE = 323.0  # K


@dataclass(frozen=True)
class RefGel:
    """Parameters of one gel as stated in docs/design.md, section 5.1 (SI units, ``G`` in the as-cured state)."""

    name: str
    G: float
    chi_sw: float
    chi_col: float
    D_cold: float
    D_hot: float
    T_tr: float = 318.0
    width: float = 8.0

    def chi(self, T: float) -> float:
        """Flory-Huggins parameter at ``T`` (K)."""
        return self.chi_sw + (self.chi_col - self.chi_sw) * 0.5 * (1.0 + np.tanh((T - self.T_tr) / self.width))

    def diffusivity(self, T: float) -> float:
        """Solvent diffusivity ``D(T)`` (m^2/s) of the mobility ``D c / (R T)``."""
        return self.D_cold + (self.D_hot - self.D_cold) * 0.5 * (1.0 + np.tanh((T - self.T_tr) / self.width))

    @cached_property
    def phi0(self) -> float:
        """Polymer fraction of the stress-free cured state (bath equilibrium at ``T_CURE``)."""
        chi = self.chi(T_CURE)
        return brentq(lambda p: np.log(1.0 - p) + p + chi * p * p, 1e-6, 1.0 - 1e-9, xtol=1e-16, rtol=1e-15)


#: docs/design.md, section 5.1: chi 0.8031 (cold, swollen) to 1.0483 (hot, collapsed), G = 2.32 kPa, D 1e-11 to 1e-10 m^2/s.
REF_PNIPAM = RefGel("pNIPAM", 2320.0, 0.8031, 1.0483, 1e-11, 1e-10)
#: pAAm as documented in docs/fea.md: G = 15.36 G_pNIPAM, chi = 0.6, D = 1e-9 m^2/s, none temperature dependent.
REF_PAAM = RefGel("pAAm", 15.36 * 2320.0, 0.6, 0.6, 1e-9, 1e-9)


def free_energy(stretches, mu, T: float, gel: RefGel):
    """``psi`` (J/m^3) for principal stretches ``stretches = (l1, l2, l3)`` (real or complex arrays)."""
    l1, l2, l3 = stretches
    J = l1 * l2 * l3
    phi0 = gel.phi0
    network = 0.5 * gel.G * (l1**2 + l2**2 + l3**2 - 3.0 - 2.0 * np.log(J))
    mixing = R * T / OMEGA * ((J - phi0) * np.log(1.0 - phi0 / J) + gel.chi(T) * phi0 * (1.0 - phi0 / J))
    return network + mixing - mu * (J - phi0) / OMEGA


def _free_energy_F(F, lam3, mu, T: float, gel: RefGel):
    """``psi`` for an in-plane deformation gradient ``F`` (..., 2, 2) and out-of-plane stretch ``lam3``.

    Written with the invariants ``I1 = |F|^2 + lam3^2`` and ``J = det F lam3`` (complex-safe).
    """
    J = (F[..., 0, 0] * F[..., 1, 1] - F[..., 0, 1] * F[..., 1, 0]) * lam3
    phi0 = gel.phi0
    I1 = F[..., 0, 0] ** 2 + F[..., 0, 1] ** 2 + F[..., 1, 0] ** 2 + F[..., 1, 1] ** 2 + lam3**2
    network = 0.5 * gel.G * (I1 - 3.0 - 2.0 * np.log(J))
    mixing = R * T / OMEGA * ((J - phi0) * np.log(1.0 - phi0 / J) + gel.chi(T) * phi0 * (1.0 - phi0 / J))
    return network + mixing - mu * (J - phi0) / OMEGA


def first_piola_2d(F: np.ndarray, mu: np.ndarray, T: float, gel: RefGel, lam3: float = 1.0) -> np.ndarray:
    """In-plane first Piola-Kirchhoff stress ``dpsi/dF`` (Pa), shape (..., 2, 2), by complex steps.

    Each component is ``Im psi(F + i h E_iJ) / h`` with ``h = 1e-30``: exact to
    rounding (no subtractive cancellation), and independent of any stress
    formula.
    """
    F = np.asarray(F, dtype=float)
    mu = np.asarray(mu, dtype=float)
    P = np.empty(F.shape)
    h = 1e-30
    for i in range(2):
        for j in range(2):
            Fc = F.astype(complex)
            Fc[..., i, j] += 1j * h
            P[..., i, j] = _free_energy_F(Fc, lam3, mu, T, gel).imag / h
    return P


def _d_dlam(f, lam: float) -> float:
    """First derivative of a scalar function by a complex step (exact to rounding)."""
    h = 1e-30
    return float(np.imag(f(lam + 1j * h)) / h)


def _second_derivative_at_0(f, h: float = 2e-4) -> float:
    """Second derivative at 0: fourth-order central differences of the complex-step first derivative."""
    g = [_d_dlam(f, k * h) for k in (-2, -1, 1, 2)]
    return (g[0] - 8 * g[1] + 8 * g[2] - g[3]) / (12 * h)


def equilibrium_stretch(T: float, gel: RefGel, kinematics: str, mu: float = 0.0) -> float:
    """In-plane stretch of a free, homogeneous block that minimises ``psi`` at ``T`` and ``mu``.

    Parameters
    ----------
    kinematics : {"plane_strain", "isotropic", "confined"}
        ``plane_strain``: stretches ``(l, l, 1)``; ``isotropic`` (free 3-D
        swelling, also generalised plane strain with a free out-of-plane
        stretch): ``(l, l, l)``; ``confined`` (a layer bonded to a rigid base,
        free on top): ``(1, l, 1)``.

    Returns
    -------
    float
        The stretch ``l`` of the global minimum over ``J > phi0``: a grid search
        for the lowest energy, then a root of the (complex-step) derivative
        inside the bracketing grid cells, refined by ``minimize_scalar``'s bracket.
    """
    if kinematics == "plane_strain":
        def f(lam):
            return free_energy((lam, lam, 1.0), mu, T, gel)
        lo = np.sqrt(gel.phi0) * (1 + 1e-9)
    elif kinematics == "confined":
        def f(lam):
            return free_energy((1.0, lam, 1.0), mu, T, gel)
        lo = gel.phi0 * (1 + 1e-9)
    elif kinematics == "isotropic":
        def f(lam):
            return free_energy((lam, lam, lam), mu, T, gel)
        lo = gel.phi0 ** (1 / 3) * (1 + 1e-9)
    else:
        raise ValueError(f"kinematics must be 'plane_strain', 'isotropic' or 'confined', got {kinematics!r}")
    grid = np.linspace(lo, 3.0, 4001)
    k = int(np.argmin(f(grid)))
    a, b = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
    coarse = minimize_scalar(f, bounds=(a, b), method="bounded", options={"xatol": 1e-12})
    return brentq(lambda lam: _d_dlam(f, lam), a, b, xtol=1e-15, rtol=1e-15) if \
        _d_dlam(f, a) < 0 < _d_dlam(f, b) else float(coarse.x)


def drained_moduli(T: float, gel: RefGel) -> tuple[float, float]:
    """Shear and bulk modulus (Pa) of the drained gel (``mu = 0``) linearised about the cured state.

    The shear modulus is the second derivative of ``psi`` along an isochoric
    shear ``(1 + g, 1/(1 + g), 1)``: ``d2psi/dg2 = 4 G`` at ``g = 0``, so
    ``G = psi''/4``; the bulk modulus is ``K = d2psi/de2 / 9`` along the
    dilatation ``(1 + e)(1, 1, 1)``. Both by central differences of the
    complex-step first derivative.
    """

    def shear(g):
        return free_energy((1 + g, 1 / (1 + g), 1.0), 0.0, T, gel)

    def dilate(e):
        return free_energy((1 + e, 1 + e, 1 + e), 0.0, T, gel)

    return _second_derivative_at_0(shear) / 4, _second_derivative_at_0(dilate) / 9


def collective_diffusivity(T: float, gel: RefGel) -> float:
    """Linearised collective diffusivity (m^2/s) of a laterally confined layer about the cured state.

    Along the confined path ``(1, 1 + e, 1)`` a traction-free top gives
    ``mu = Omega dpsi0/de`` (``psi0``: the free energy at ``mu = 0``), so
    ``dmu/de = Omega M`` with the confined modulus ``M = d2psi0/de2`` at ``e = 0``;
    with ``dC/dt = e_t / Omega`` and the flux ``-(D C / R T) dmu/dy``,
    ``C = (1 - phi0) / Omega``, the thickness strain obeys ``e_t = D_c e_yy`` with
    ``D_c = D (1 - phi0) Omega M / (R T)``.
    """
    def confined(e):
        return free_energy((1.0, 1.0 + e, 1.0), 0.0, T, gel)

    M = _second_derivative_at_0(confined)
    return float(gel.diffusivity(T) * (1 - gel.phi0) * OMEGA * M / (R * T))


def from_layer(layer) -> RefGel:
    """The parameters (not the formulas) of a solver ``GelLayer`` as a :class:`RefGel`."""
    return RefGel(layer.name, layer.shear_modulus_Pa, layer.chi_swollen, layer.chi_collapsed, layer.D_cold_m2_s,
                  layer.D_hot_m2_s, layer.T_transition_K, layer.transition_width_K)


def laminate_curvature(layers, kinematics: str) -> float:
    """Curvature (1/m) of a free laminate of linear isotropic layers with isotropic eigenstrains.

    Beam-laminate theory, derived here: far from the ends the layers carry
    only in-plane stresses (``sigma_yy = sigma_xy = 0``), the axial strain is
    ``eps_xx = e0 + k y`` and, with ``Q = E/(1 - nu^2) [[1, nu], [nu, 1]]``,
    ``(sigma_xx, sigma_zz) = Q (eps_xx - s, eps_zz - s)`` in each layer (``s`` its eigenstrain).
    The conditions are zero axial force and moment, ``int sigma_xx dy = 0`` and
    ``int sigma_xx y dy = 0``, and for the out-of-plane direction either
    ``eps_zz = 0`` (``"plane_strain"``) or a uniform unknown ``eps_zz`` with zero net force
    ``int sigma_zz dy = 0`` (``"generalised_plane_strain"``): a 2x2 or 3x3 linear system.

    Parameters
    ----------
    layers : sequence of (thickness_m, E_Pa, nu, eigenstrain)
        From the bottom (y = 0) up.
    kinematics : {"plane_strain", "generalised_plane_strain"}

    Returns
    -------
    float
        Signed as :func:`fea.plants.hydrogel.fit_curvature`: positive when the
        strip's ends bend up (the bottom is the longer side).
    """
    if kinematics not in ("plane_strain", "generalised_plane_strain"):
        raise ValueError(f"unknown kinematics {kinematics!r}")
    gps = kinematics == "generalised_plane_strain"
    n = 3 if gps else 2
    A, rhs = np.zeros((n, n)), np.zeros(n)
    y0 = 0.0
    for t, E, nu, s in layers:
        y1 = y0 + t
        m0, m1, m2 = y1 - y0, (y1**2 - y0**2) / 2, (y1**3 - y0**3) / 3  # int 1, y, y^2 dy
        q11, q12 = E / (1 - nu**2), nu * E / (1 - nu**2)
        # sigma_xx = q11 (e0 + k y - s) + q12 (ez - s);  sigma_zz = q12 (e0 + k y - s) + q11 (ez - s)
        A[0, :2] += q11 * np.array([m0, m1])
        A[1, :2] += q11 * np.array([m1, m2])
        rhs[0] += (q11 + q12) * s * m0
        rhs[1] += (q11 + q12) * s * m1
        if gps:
            A[0, 2] += q12 * m0
            A[1, 2] += q12 * m1
            A[2] += np.array([q12 * m0, q12 * m1, q11 * m0])
            rhs[2] += (q11 + q12) * s * m0
        y0 = y1
    e0_k = np.linalg.solve(A, rhs)
    # k > 0 stretches the top: the strip arches with its ends down, negative in the fit convention
    return float(-e0_k[1])
