"""Neo-Hookean + Flory-Huggins gel: free energy, stress, solvent content and tangents (docs/design.md, section 5.1).

Conventions and units
---------------------
* Plane strain, total Lagrangian. ``F`` is the in-plane deformation gradient
  (..., 2, 2) relative to the **as-cured** state at ``T_cure = 323 K``; the
  out-of-plane stretch is 1, so ``J = det F`` and ``I1 = tr(F^T F) + 1``.
* ``G`` is the shear modulus of the network **in the as-cured state** (the
  reference), Pa. The reference is stress free: each gel's reference polymer
  fraction ``phi0`` is its free-swelling equilibrium in the bath (``mu = 0``)
  at ``T_cure``, the root of ``ln(1 - phi) + phi + chi(T_cure) phi^2 = 0``
  (the network term vanishes at ``F = I``).
* Molecular incompressibility: ``phi = phi0 / J`` and the solvent per reference
  volume is ``C = (J - phi0) / Omega`` (mol/m^3), ``Omega = 1.8e-5 m^3/mol``.
* ``mu`` is the solvent chemical potential in J/mol (0: pure bath water).
  Energies are per reference volume (J/m^3), stresses are first
  Piola-Kirchhoff (Pa).

Free energy, Legendre-transformed so that ``(F, mu)`` are the primary fields::

    psi(F, mu) = G/2 (I1 - 3 - 2 ln J)
               + (R T / Omega) [(J - phi0) ln(1 - phi0/J) + chi(T) phi0 (1 - phi0/J)]
               - mu (J - phi0) / Omega

which gives ``P = G (F - F^-T) + J (Pi(J) - mu/Omega) F^-T`` with the mixing
pressure ``Pi = (R T / Omega) (ln(1 - phi) + phi + chi phi^2)``.

``chi(T) = chi_swollen + (chi_collapsed - chi_swollen) (1 + tanh((T - T_tr)/Delta)) / 2``
with ``chi_swollen = 0.8031`` on the cold side and ``chi_collapsed = 1.0483`` on
the hot side. The published table labels these two values the other way round
(0.8031 as "high temperature"); that assignment makes pNIPAM swell on heating,
which is unphysical, so the cold side gets the smaller value here. With it the
free, unconstrained (3-D) swelling strain relative to the cured state is
+8.5 % at 20 C, +4.6 % at 41 C and -1.4 % at 65 C. The diffusivity follows the
same sigmoid from ``D_cold = 1e-11`` to ``D_hot = 1e-10 m^2/s``.

Passive pAAm: ``G = 15.36 G_pNIPAM`` and a temperature-independent
``chi = 0.6``. The value is our choice (no published one is at hand): a
hydrophilic polyacrylamide network with ``chi`` just above 1/2 has a stress-free
cured state (``phi0 = 0.26``, about three quarters water) and, having no
transition, does not swell or shrink with temperature. Its solvent diffusivity
is its own and temperature-independent (``PAAM_DIFFUSIVITY_M2_S``, 1e-9 m^2/s):
inheriting pNIPAM's sigmoid gave pAAm a collective diffusivity of 6e-14 m^2/s,
a 46 h slow mode through 100 um that made the passive layer shrink transiently
and the bilayer bend the wrong way at the start of cooling.

``D`` is the solvent diffusivity in the mobility ``M = D c / (R T)`` of the flux
``j = -M grad mu``; the rate of swelling is set by the collective diffusivity
``D_c = D (lambda - phi0) Omega K_eff / (R T lambda^2)`` (:func:`collective_diffusivity`),
which is ``D`` times a factor of order ``Omega K_eff / (R T)``: 0.17 for pNIPAM at
T_cure (D_c = 1.3e-11 m^2/s, H^2/D_c = 12 min through 100 um; 2.3e-12 and 73 min at
20 C) and 0.006 for pAAm (5.9e-12 m^2/s, 28 min).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from fea.fem.elements import inverse_transpose_2x2

__all__ = ["R_GAS", "OMEGA", "T_CURE_K", "PAAM_DIFFUSIVITY_M2_S", "GelLayer", "PNIPAM", "PAAM", "mixing_pressure", "free_energy",
           "first_piola", "gel_state", "solvent_content", "stress_tangent", "stress_mu_tangent", "content_tangent",
           "free_swelling_J", "confined_swelling_stretch", "collective_diffusivity"]

R_GAS = 8.314462618  # J/(mol K)
OMEGA = 1.8e-5  # m^3/mol, molar volume of water
T_CURE_K = 323.0


def _sigmoid(T_K, low, high, T_tr, width):
    return low + (high - low) * 0.5 * (1.0 + np.tanh((np.asarray(T_K, dtype=float) - T_tr) / width))


@dataclass(frozen=True)
class GelLayer:
    """Material parameters of one gel layer (SI units; ``G`` in the as-cured state)."""

    name: str
    shear_modulus_Pa: float
    chi_swollen: float
    chi_collapsed: float
    T_transition_K: float = 318.0
    transition_width_K: float = 8.0
    D_cold_m2_s: float = 1e-11
    D_hot_m2_s: float = 1e-10
    volume_viscosity_Pa_s: float = 0.0

    def __post_init__(self) -> None:
        for field in ("shear_modulus_Pa", "transition_width_K", "D_cold_m2_s", "D_hot_m2_s"):
            value = getattr(self, field)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{self.name}: {field} must be positive and finite, got {value!r}")
        if not (np.isfinite(self.volume_viscosity_Pa_s) and self.volume_viscosity_Pa_s >= 0):
            raise ValueError(f"{self.name}: volume_viscosity_Pa_s must be >= 0 and finite, "
                             f"got {self.volume_viscosity_Pa_s!r}")
        if min(self.chi_swollen, self.chi_collapsed) <= 0.5:
            raise ValueError(f"{self.name}: chi must exceed 1/2 for a stress-free cured state, got "
                             f"chi_swollen = {self.chi_swollen!r}, chi_collapsed = {self.chi_collapsed!r}")

    def chi(self, T_K) -> np.ndarray:
        """Flory-Huggins parameter at temperature ``T_K`` (K)."""
        return _sigmoid(T_K, self.chi_swollen, self.chi_collapsed, self.T_transition_K, self.transition_width_K)

    def diffusivity(self, T_K) -> np.ndarray:
        """Solvent diffusivity (m^2/s) at ``T_K`` (K)."""
        return _sigmoid(T_K, self.D_cold_m2_s, self.D_hot_m2_s, self.T_transition_K, self.transition_width_K)

    @cached_property
    def phi0(self) -> float:
        """Reference polymer fraction: the stress-free bath equilibrium at ``T_CURE_K``."""
        from scipy.optimize import brentq  # deferred: ~0.9 s (docs/design.md, section 10)

        chi = float(self.chi(T_CURE_K))
        return brentq(lambda p: np.log1p(-p) + p + chi * p * p, 1e-9, 1 - 1e-12, xtol=1e-15, rtol=1e-15)


#: Solvent (water) diffusivity in pAAm, m^2/s, temperature-independent. Water's self-diffusivity
#: is 2.3e-9 m^2/s at 25 C; Mackie and Meares' obstruction factor ((1 - phi)/(1 + phi))^2 at the
#: cured polymer fraction phi0 = 0.244 gives 0.37 of it, 0.85e-9, rounded to 1e-9. The implied
#: collective diffusivity is 5.9e-12 m^2/s at T_cure (``collective_diffusivity``), inside the
#: 1e-12 to 1e-11 m^2/s measured for polyacrylamide gels (Tanaka and Fillmore 1979 report
#: 3e-11 for a more dilute gel); 100 um of pAAm then equilibrates in H^2/D_c = 28 min.
PAAM_DIFFUSIVITY_M2_S = 1e-9

PNIPAM = GelLayer("pNIPAM", 2320.0, 0.8031, 1.0483)
PAAM = GelLayer("pAAm", 15.36 * 2320.0, 0.6, 0.6, D_cold_m2_s=PAAM_DIFFUSIVITY_M2_S, D_hot_m2_s=PAAM_DIFFUSIVITY_M2_S)


def mixing_pressure(J: np.ndarray, T_K: float, layer: GelLayer) -> tuple[np.ndarray, np.ndarray]:
    """Mixing pressure ``Pi(J)`` (Pa) and its derivative ``dPi/dJ``."""
    phi = layer.phi0 / J
    chi = layer.chi(T_K)
    scale = R_GAS * T_K / OMEGA
    Pi = scale * (np.log1p(-phi) + phi + chi * phi**2)
    dPi = scale * (-phi / J) * (-1.0 / (1.0 - phi) + 1.0 + 2.0 * chi * phi)
    return Pi, dPi


def _check_J(J: np.ndarray, layer: GelLayer) -> None:
    if np.any(J <= layer.phi0):
        raise ValueError(f"{layer.name}: J = {float(np.min(J))!r} is at or below the polymer fraction "
                         f"phi0 = {layer.phi0:.6f}; the gel cannot lose more solvent than it holds")


def free_energy(F: np.ndarray, mu: np.ndarray, T_K: float, layer: GelLayer) -> np.ndarray:
    """``psi(F, mu)`` per reference volume (J/m^3), shape F.shape[:-2]."""
    F = np.asarray(F, dtype=float)
    J, _ = inverse_transpose_2x2(F)
    _check_J(J, layer)
    phi0 = layer.phi0
    I1 = np.sum(F**2, axis=(-2, -1)) + 1.0
    elastic = 0.5 * layer.shear_modulus_Pa * (I1 - 3.0 - 2.0 * np.log(J))
    mixing = R_GAS * T_K / OMEGA * ((J - phi0) * np.log1p(-phi0 / J) + layer.chi(T_K) * phi0 * (1 - phi0 / J))
    return elastic + mixing - np.asarray(mu) * (J - phi0) / OMEGA


def first_piola(F: np.ndarray, mu: np.ndarray, T_K: float, layer: GelLayer) -> np.ndarray:
    """First Piola-Kirchhoff stress ``dpsi/dF`` (Pa) in plane strain, shape (..., 2, 2); see :func:`gel_state`."""
    F = np.asarray(F, dtype=float)
    P, _, _, _ = gel_state(F, 1.0, mu, T_K, layer, tangent=False)
    return P[..., :4].reshape(F.shape)


def gel_state(F: np.ndarray, stretch_z: float, mu: np.ndarray, T_K: float, layer: GelLayer,
              tangent: bool = True, mixing_pressure_Pa: np.ndarray | None = None,
              viscous_modulus_Pa: float = 0.0, J_prev: np.ndarray | None = None
              ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray, np.ndarray]:
    """Stress, tangents and solvent content with an out-of-plane stretch (generalised plane strain).

    The deformation gradient is block diagonal, ``diag(F, stretch_z)``, written
    as the 5-vector ``f = (F_00, F_01, F_10, F_11, F_33)``. Then
    ``J = det F * stretch_z``, ``I1 = |F|^2 + stretch_z^2`` and, with
    ``g = (F^-T flattened, 1 / stretch_z)`` and ``p = J (Pi(J) - mu / Omega)``::

        P = G (f - g) + p g
        dP/df = G I + (G - p) S + J dp/dJ g g^T
        dP/dmu = -(J / Omega) g,    C = (J - phi0) / Omega,    dC/df = (J / Omega) g

    where ``S`` is ``(F^-T)_iL (F^-T)_kJ`` on the in-plane block and ``g_4^2``
    on the out-of-plane entry. ``stretch_z = 1`` is plane strain.

    Parameters
    ----------
    F : ndarray, shape (..., 2, 2)
        In-plane deformation gradient.
    stretch_z : float
        Out-of-plane stretch (uniform).
    mu : ndarray, shape (...)
        Chemical potential, J/mol.
    T_K : float
    layer : GelLayer
    tangent : bool
        Compute ``dP/df`` (else ``None``).
    mixing_pressure_Pa : ndarray, shape (...), optional
        Use this mixing pressure instead of ``Pi(J)`` (the assembly passes the
        element-wise projected one) and leave its derivative out of ``A``: the
        caller adds the tangent of the projected term.
    viscous_modulus_Pa : float
        ``eta_v / dt`` (Pa) of a backward-Euler step: the volumetric network
        viscosity adds ``eta_v (J - J_prev) / dt`` to the pressure ``Pi`` (the
        derivative of the incremental potential ``eta_v (J - J_prev)^2 / (2 dt)``);
        0 leaves the elastic gel.
    J_prev : ndarray, shape (...), optional
        Volume ratio at the start of the step (needed with ``viscous_modulus_Pa``).

    Returns
    -------
    P : ndarray, shape (..., 5)
        First Piola-Kirchhoff stress components conjugate to ``f``, Pa.
    A : ndarray, shape (..., 5, 5) or None
    dP_dmu : ndarray, shape (..., 5)
    C : ndarray, shape (...)
        Solvent per reference volume, mol/m^3.
    """
    F = np.asarray(F, dtype=float)
    J2, inv_T = inverse_transpose_2x2(F)
    J = J2 * stretch_z
    if mixing_pressure_Pa is None:
        _check_J(J, layer)
        Pi, dPi = mixing_pressure(J, T_K, layer)
    else:  # the admissibility J > phi0 is the caller's, on its projected J
        if np.any(J <= 0):
            raise ValueError(f"{layer.name}: J = {float(np.min(J))!r} <= 0, an inverted point")
        Pi, dPi = np.asarray(mixing_pressure_Pa, dtype=float), 0.0
    if viscous_modulus_Pa:
        Pi = Pi + viscous_modulus_Pa * (J - J_prev)
        dPi = dPi + viscous_modulus_Pa
    mu = np.asarray(mu, dtype=float)
    p = J * (Pi - mu / OMEGA)
    shape = F.shape[:-2]
    f = np.concatenate([F.reshape(shape + (4,)), np.full(shape + (1,), float(stretch_z))], axis=-1)
    g = np.concatenate([inv_T.reshape(shape + (4,)), np.full(shape + (1,), 1.0 / stretch_z)], axis=-1)
    G = layer.shear_modulus_Pa
    P = G * (f - g) + p[..., None] * g
    A = None
    if tangent:
        S = np.zeros(shape + (5, 5))
        # S_iJkL = (F^-T)_iL (F^-T)_kJ, by broadcasting (einsum is slow on 2 x 2 blocks)
        S[..., :4, :4] = (inv_T[..., :, None, None, :] * np.swapaxes(inv_T, -1, -2)[..., None, :, :, None]
                          ).reshape(shape + (4, 4))
        S[..., 4, 4] = 1.0 / stretch_z**2
        dp_dJ = Pi - mu / OMEGA + J * dPi
        A = (G - p)[..., None, None] * S
        A += (dp_dJ * J)[..., None, None] * g[..., :, None] * g[..., None, :]
        A[..., range(5), range(5)] += G
    return P, A, -(J / OMEGA)[..., None] * g, (J - layer.phi0) / OMEGA


def solvent_content(F: np.ndarray, layer: GelLayer) -> np.ndarray:
    """Solvent per reference volume ``C = (J - phi0) / Omega`` (mol/m^3) = ``-dpsi/dmu``."""
    J, _ = inverse_transpose_2x2(np.asarray(F, dtype=float))
    return (J - layer.phi0) / OMEGA


def stress_tangent(F: np.ndarray, mu: np.ndarray, T_K: float, layer: GelLayer) -> np.ndarray:
    """``dP_iJ / dF_kL`` in plane strain, shape (..., 2, 2, 2, 2); see :func:`gel_state`."""
    F = np.asarray(F, dtype=float)
    _, A, _, _ = gel_state(F, 1.0, mu, T_K, layer)
    return A[..., :4, :4].reshape(F.shape[:-2] + (2, 2, 2, 2))


def stress_mu_tangent(F: np.ndarray, layer: GelLayer) -> np.ndarray:
    """``dP / dmu = -(J / Omega) F^-T`` (Pa mol/J), shape (..., 2, 2)."""
    J, inv_T = inverse_transpose_2x2(np.asarray(F, dtype=float))
    return -(J / OMEGA)[..., None, None] * inv_T


def content_tangent(F: np.ndarray, layer: GelLayer) -> np.ndarray:
    """``dC / dF = (J / Omega) F^-T`` (mol/m^3), shape (..., 2, 2); note ``dC/dF = -dP/dmu``."""
    return -stress_mu_tangent(F, layer)


def free_swelling_J(T_K: float, layer: GelLayer, plane_strain: bool = True, mu: float = 0.0) -> float:
    """Volume ratio ``J`` (current over as-cured) of a free, stress-free block in equilibrium.

    Plane strain (out-of-plane stretch 1, in-plane stretch ``sqrt(J)``): the root of
    ``Pi(J) - mu/Omega + G (1 - 1/J) = 0``; unconstrained 3-D swelling:
    ``Pi(J) - mu/Omega + G (J^(-1/3) - 1/J) = 0``.
    """
    from scipy.optimize import brentq  # deferred: ~0.9 s (docs/design.md, section 10)

    G = layer.shear_modulus_Pa

    def residual(J):
        Pi, _ = mixing_pressure(np.asarray(J), T_K, layer)
        elastic = G * (1 - 1 / J) if plane_strain else G * (J ** (-1 / 3) - 1 / J)
        return float(Pi - mu / OMEGA + elastic)

    lo = layer.phi0 * (1 + 1e-12)
    return brentq(residual, lo, 1e3, xtol=1e-14, rtol=1e-15, maxiter=500)


def confined_swelling_stretch(T_K: float, layer: GelLayer, mu: float = 0.0) -> float:
    """Thickness stretch of a layer bonded to a rigid base (no in-plane strain) in equilibrium.

    With ``F = diag(1, lambda)`` and a traction-free top, ``P_yy = 0`` gives the root of
    ``G (lambda - 1/lambda) + Pi(lambda) - mu / Omega = 0``.
    """
    from scipy.optimize import brentq  # deferred: ~0.9 s (docs/design.md, section 10)

    G = layer.shear_modulus_Pa

    def residual(lam):
        Pi, _ = mixing_pressure(np.asarray(lam), T_K, layer)
        return float(G * (lam - 1 / lam) + Pi - mu / OMEGA)

    return brentq(residual, layer.phi0 * (1 + 1e-12), 1e3, xtol=1e-14, rtol=1e-15, maxiter=500)


def collective_diffusivity(T_K: float, layer: GelLayer, stretch: float = 1.0) -> float:
    """Linearised collective diffusivity (m^2/s) of a laterally confined layer at thickness stretch ``stretch``.

    The thickness obeys ``d lambda/dt = d/dY (D_c d lambda/dY)`` with
    ``D_c = D (lambda - phi0) Omega (G (1 + 1/lambda^2) + dPi/dlambda) / (R T lambda^2)``.
    """
    lam = float(stretch)
    _, dPi = mixing_pressure(np.asarray(lam), T_K, layer)
    mu_prime = OMEGA * (layer.shear_modulus_Pa * (1 + 1 / lam**2) + float(dPi))
    return float(layer.diffusivity(T_K)) * (lam - layer.phi0) * mu_prime / (R_GAS * T_K * lam**2)
