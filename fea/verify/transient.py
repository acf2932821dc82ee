"""Transient checks: swelling kinetics, a converged fine reference, mass balance and the oscillation bound.

Problem: a gel layer of thickness ``H`` bonded to a rigid, impermeable base
(no lateral strain, plane strain), the bath (``mu = 0``) on top, the bath
temperature stepped at ``t = 0``.

* :func:`kinetics`: the thickness history against Crank's plane-sheet series
  with the linearised collective diffusivity ``D_c`` (a closed form, with
  ``D_c`` and the final stretch from :mod:`fea.verify.reference`); plus the
  half-time ratios for doubled thickness (4) and tenfold diffusivity (10):
  exact by self-similarity of the scaled problem, so an identity of the
  discretisation, not verification.
* :func:`kinetics_richardson`: the same history on refined grids, time and
  space separately (each step split in two, then four; the element size
  halved, then quartered); the observed orders (theory: backward Euler 1,
  Q2/Q1 space 2) and the error of the default run against the
  Richardson-extrapolated reference.
* :func:`mass_conservation`: solvent gained against the time-integrated bath
  flux (the ``mu`` reactions). The Galerkin weak form with the constant test
  function makes this an algebraic identity: reported, not verification.
* :func:`oscillation`: after a sudden change ``mu`` stays between its
  initial (undrained) value and the bath value when the first step is at
  least ``0.2 h^2 / D_c``; for pNIPAM a temperature step, for pAAm (whose
  ``chi`` does not depend on temperature) a step of the bath potential.
"""

from __future__ import annotations

import numpy as np

from fea.fem.assembly import assemble, discretise
from fea.fem.material import OMEGA, PNIPAM, T_CURE_K, GelLayer
from fea.fem.mesh import layered_rectangle
from fea.fem.newton import solve_step
from fea.verify.reference import collective_diffusivity, equilibrium_stretch, free_energy, from_layer

__all__ = ["crank_series", "swell_layer", "kinetics", "kinetics_richardson", "mass_conservation", "oscillation",
           "CRANK_TOLERANCE", "OSCILLATION_TOLERANCE"]

#: Largest difference of the uptake fraction from Crank's series (0.25 K step, default run).
CRANK_TOLERANCE = 0.02
#: Largest excursion of mu outside its bounds, as a fraction of the jump, for steps >= 0.2 h^2/D_c.
OSCILLATION_TOLERANCE = 0.01
#: Tolerance on observed orders (against the theoretical order).
ORDER_TOLERANCE = 0.3
#: Largest difference of the default run's uptake fraction from the extrapolated reference.
RICHARDSON_TOLERANCE = 0.02
_NEWTON = {"tol_residual": 1e-10, "tol_increment": 1e-10}


def crank_series(t_over_tau: np.ndarray, terms: int = 200) -> np.ndarray:
    """Plane sheet, one face exposed, the other impermeable: fraction of the final uptake.

    ``1 - sum_m 8 / ((2m+1)^2 pi^2) exp(-(2m+1)^2 pi^2 t / (4 tau))`` with ``tau = H^2 / D``
    (Crank, The Mathematics of Diffusion, eq. 4.18 with ``l = H``).
    """
    m = np.arange(terms)[:, None]
    t = np.atleast_1d(t_over_tau)
    return 1 - np.sum(8 / ((2 * m + 1) ** 2 * np.pi**2) * np.exp(-((2 * m + 1) ** 2) * np.pi**2 * t / 4), 0)


def _substrate_layer(H: float, layer: GelLayer, ny: int):
    mesh = layered_rectangle(H / 4, [H], nx=1, ny_per_layer=ny)
    disc = discretise(mesh, [layer])
    n = mesh.n_nodes
    top, bottom = mesh.boundaries["top"], mesh.boundaries["bottom"]
    top_v = mesh.vertex_of_node[top]
    # no lateral strain, a fixed base, the bath (mu prescribed) on top, impermeable elsewhere
    bath = 2 * n + top_v[top_v >= 0]
    fixed = np.unique(np.concatenate([2 * np.arange(n), 2 * bottom + 1, bath]))
    return mesh, disc, fixed, top, bath


def _default_times(tau: float, steps: int) -> np.ndarray:
    return np.concatenate([[0.0], np.geomspace(2e-3 * tau, 2 * tau, steps)])


def _history(H: float, layer: GelLayer, T_K: float, times: np.ndarray, ny: int) -> np.ndarray:
    """Thickness (m) at ``times`` (s) after the bath steps from ``T_cure`` to ``T_K`` at t = 0."""
    mesh, disc, fixed, top, _ = _substrate_layer(H, layer, ny)
    U = np.zeros(disc.n_dof)
    thickness = [H]
    for dt in np.diff(times):
        U = solve_step(disc, U, U, T_K, dt, fixed, **_NEWTON).U
        thickness.append(H + U[2 * top[0] + 1])
    return np.array(thickness)


def swell_layer(H: float, layer: GelLayer, T_new_K: float, steps: int = 100, ny: int = 8):
    """Step the bath from T_cure to ``T_new_K`` at t = 0 (geometric steps from 2e-3 tau to 2 tau).

    Returns
    -------
    t_over_tau, fraction : ndarray, shape (steps + 1,)
        Time over ``tau = H^2 / D_c`` and ``(H(t) - H0) / (H_inf - H0)``, with
        ``D_c`` and the final confined stretch ``H_inf / H0`` from :mod:`fea.verify.reference`.
    tau : float
        s.
    """
    ref = from_layer(layer)
    tau = H**2 / collective_diffusivity(T_new_K, ref)
    times = _default_times(tau, steps)
    lam_inf = equilibrium_stretch(T_new_K, ref, "confined")
    return times / tau, (_history(H, layer, T_new_K, times, ny) / H - 1) / (lam_inf - 1), tau


def kinetics(H: float = 1e-4, step_K: float = 0.25, steps: int = 100, ny: int = 8) -> dict:
    """Thickness history against the plane-sheet series, and the half-time ratios (identities)."""
    T = T_CURE_K - step_K
    t, frac, tau = swell_layer(H, PNIPAM, T, steps, ny)
    series = crank_series(t)

    def half_time(H_, layer):
        tt, ff, ta = swell_layer(H_, layer, T, max(40, steps // 2), ny)
        return float(np.interp(0.5, ff, tt)) * ta

    fast = GelLayer("pNIPAM x10 D", PNIPAM.shear_modulus_Pa, PNIPAM.chi_swollen, PNIPAM.chi_collapsed,
                    D_cold_m2_s=10 * PNIPAM.D_cold_m2_s, D_hot_m2_s=10 * PNIPAM.D_hot_m2_s)
    base = half_time(H, PNIPAM)
    doubled, tenfold = half_time(2 * H, PNIPAM) / base, base / half_time(H, fast)
    error = float(np.abs(frac - series).max())
    return {
        "step_K": step_K, "tau_s": tau,
        "series": [{"t_over_tau": float(a), "fraction_fe": float(b), "fraction_series": float(c)}
                   for a, b, c in zip(t[::5], frac[::5], series[::5])],
        "max_abs_error": error, "error": error, "tolerance": CRANK_TOLERANCE, "kind": "verification",
        "half_time_ratio_double_thickness": doubled,
        "half_time_ratio_tenfold_diffusivity": tenfold,
        "half_time_checks": [
            {"name": "half time, 2 x thickness", "value": doubled, "expected": 4.0, "error": abs(doubled / 4 - 1),
             "tolerance": 1e-3, "kind": "identity"},
            {"name": "half time, 10 x D", "value": tenfold, "expected": 10.0, "error": abs(tenfold / 10 - 1),
             "tolerance": 1e-3, "kind": "identity"}],
    }


def _richardson(coarse: np.ndarray, medium: np.ndarray, fine: np.ndarray, ratio: float = 2.0):
    """Observed order (max-norm of successive differences) and the extrapolated values."""
    p = float(np.log(np.abs(coarse - medium).max() / np.abs(medium - fine).max()) / np.log(ratio))
    q = float(np.clip(p, 0.5, 4.0))
    return p, fine + (fine - medium) / (ratio**q - 1)


def kinetics_richardson(H: float = 1e-4, step_K: float = 0.25, steps: int = 100, ny: int = 8) -> dict:
    """Error of the default kinetics run against a Richardson-extrapolated fine reference.

    Time: every step of the default (geometric) grid split into 2 and 4
    equal steps at ``ny`` elements; space: ``2 ny`` and ``4 ny`` elements at
    the default steps. Each gives an observed order from three levels and an
    extrapolated history; the reference is the default run plus both
    extrapolated corrections (time and space errors add to leading order).
    Reported: both orders against theory (1 and 2), the default run's
    largest error (uptake fraction, at the default times) and the reference
    against Crank's series (the linearisation error of the series itself).
    """
    T = T_CURE_K - step_K
    ref = from_layer(PNIPAM)
    tau = H**2 / collective_diffusivity(T, ref)
    lam_inf = equilibrium_stretch(T, ref, "confined")
    base = _default_times(tau, steps)

    def fraction(split: int, ny_: int) -> np.ndarray:
        times = np.concatenate([[0.0]] + [np.linspace(a, b, split + 1)[1:] for a, b in zip(base[:-1], base[1:])])
        return (_history(H, PNIPAM, T, times, ny_)[::split] / H - 1) / (lam_inf - 1)

    default = fraction(1, ny)
    p_t, ext_t = _richardson(default, fraction(2, ny), fraction(4, ny))
    p_s, ext_s = _richardson(default, fraction(1, 2 * ny), fraction(1, 4 * ny))
    reference = ext_t + ext_s - default
    err_t, err_s = np.abs(default - ext_t), np.abs(default - ext_s)
    total = np.abs(default - reference)
    series = np.abs(reference - crank_series(base / tau))
    return {
        "step_K": step_K, "tau_s": tau, "steps": steps, "ny": ny,
        "order_time": p_t, "order_space": p_s,
        "max_time_error": float(err_t.max()), "max_space_error": float(err_s.max()),
        "t_over_tau_of_max_error": float(base[np.argmax(total)] / tau),
        "checks": [
            {"name": "order in time (steps / 2, / 4)", "value": p_t, "expected": 1.0, "error": abs(p_t - 1),
             "tolerance": ORDER_TOLERANCE, "kind": "verification"},
            {"name": "order in space (h / 2, / 4)", "value": p_s, "expected": 2.0, "error": abs(p_s - 2),
             "tolerance": ORDER_TOLERANCE, "kind": "verification"},
            {"name": "default run vs extrapolated reference", "value": float(total.max()), "expected": 0.0,
             "error": float(total.max()), "tolerance": RICHARDSON_TOLERANCE, "kind": "verification"},
            {"name": "extrapolated reference vs Crank's series", "value": float(series.max()), "expected": 0.0,
             "error": float(series.max()), "tolerance": CRANK_TOLERANCE, "kind": "verification"}],
    }


def mass_conservation(step_K: float = 3.0, steps: int = 12) -> dict:
    """Solvent gained by a layer against the integrated bath-boundary flux (the mu reactions)."""
    H = 1e-4
    mesh = layered_rectangle(H / 2, [H], nx=2, ny_per_layer=4)
    disc = discretise(mesh, [PNIPAM])
    n = mesh.n_nodes
    top, bottom = mesh.boundaries["top"], mesh.boundaries["bottom"]
    top_mu = 2 * n + mesh.vertex_of_node[top][mesh.vertex_of_node[top] >= 0]
    fixed = np.unique(np.concatenate([[2 * bottom[0]], 2 * bottom + 1, top_mu]))
    T = T_CURE_K - step_K
    U = np.zeros(disc.n_dof)
    inflow = 0.0
    for dt in np.geomspace(5.0, 500.0, steps):
        U_new = solve_step(disc, U, U, T, dt, fixed, **_NEWTON).U
        R, _ = assemble(disc, U_new, U, T, dt)
        inflow += dt * R[top_mu].sum()
        U = U_new
    F = np.eye(2) + np.einsum("eai,eqaJ->eqiJ", U[disc.u_dofs].reshape(-1, 9, 2), disc.dN2)
    J = F[..., 0, 0] * F[..., 1, 1] - F[..., 0, 1] * F[..., 1, 0]
    gained = float(((J - 1.0) / OMEGA * disc.dV).sum())
    error = abs(inflow / gained - 1)
    return {"solvent_gained_mol_per_m": gained, "integrated_flux_mol_per_m": float(inflow), "rel_error": error,
            "error": error, "tolerance": 1e-8, "kind": "identity"}


def _undrained_mu(T_K: float, layer: GelLayer) -> float:
    """``mu`` (J/mol) at which the unswollen state ``F = I`` is in equilibrium at ``T_K``: ``Omega dpsi0/dJ``."""
    ref = from_layer(layer)
    h = 1e-30
    return float(OMEGA * np.imag(free_energy((1.0 + 1j * h, 1.0, 1.0), 0.0, T_K, ref)) / h)


def oscillation(ny: int = 8, first_step_factors=(0.25, 0.02), steps: int = 15, layer: GelLayer = PNIPAM,
                bath_mu: float | None = None) -> list[dict]:
    """Largest excursion of mu outside its bounds, as a fraction of the jump, per first-step size.

    Parameters
    ----------
    ny : int
        Elements through the 100 um layer (``h = H / ny``).
    first_step_factors : sequence of float
        First step over ``h^2 / D_c``; later steps grow by 1.3.
    layer : GelLayer
    bath_mu : float, optional
        None: the bath temperature drops by 1 K below ``T_cure`` (``mu`` inside
        starts at its undrained value, the bath stays 0). Otherwise the bath
        potential steps from 0 to ``bath_mu`` (J/mol) at ``T_cure`` (inside starts at 0).

    Returns
    -------
    list of dict
        Per factor: the excursion; factors >= 0.2 are checked against
        ``OSCILLATION_TOLERANCE``, shorter ones are reported (they show the bound is real).
    """
    H = 1e-4
    if bath_mu is None:
        T, start, boundary = T_CURE_K - 1.0, _undrained_mu(T_CURE_K - 1.0, layer), 0.0
    else:
        T, start, boundary = T_CURE_K, 0.0, float(bath_mu)
    mesh, disc, fixed, _, bath = _substrate_layer(H, layer, ny)
    n = mesh.n_nodes
    lo, hi = min(start, boundary), max(start, boundary)
    D_c = collective_diffusivity(T, from_layer(layer))
    out = []
    for factor in first_step_factors:
        dt = factor * (H / ny) ** 2 / D_c
        U = np.zeros(disc.n_dof)
        U[bath] = boundary
        worst = 0.0
        for _ in range(steps):
            U = solve_step(disc, U, U, T, dt, fixed, **_NEWTON).U
            mu = U[2 * n:2 * n + mesh.n_vertices]
            worst = max(worst, (lo - mu.min()) / (hi - lo), (mu.max() - hi) / (hi - lo))
            dt *= 1.3
        entry = {"material": layer.name, "change": "temperature -1 K" if bath_mu is None else f"bath mu {bath_mu:g} J/mol",
                 "first_step_over_h2_per_Dc": factor, "max_excursion_fraction": float(worst),
                 "mu_start": start, "mu_bath": boundary}
        if factor >= 0.2:
            entry |= {"error": float(worst), "tolerance": OSCILLATION_TOLERANCE, "kind": "verification"}
        else:
            entry |= {"kind": "report"}
        out.append(entry)
    return out
