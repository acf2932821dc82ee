"""Verification suite of the gel solver: computed against analytic values (``python -m fea verify``).

Each check returns plain data; :func:`run_all` collects them and the CLI
prints a table and writes JSON. The pytest suite runs the same functions at
coarser settings.

* ``free_swelling``: a free block held at T reaches the analytic plane-strain
  volume ratio (current over as-cured volume).
* ``kinetics``: a layer bonded to a rigid impermeable base after a small bath
  step, against Crank's plane-sheet series with the linearised collective
  diffusivity; half-time ratios for doubled thickness and tenfold diffusivity.
* ``mass_conservation``: solvent gained against the time-integrated flux
  through the bath boundary.
* ``tangent_check``: the assembled tangent against central finite differences
  of the residual at random states of a bilayer mesh.
* ``oscillation``: after a sudden bath change, ``mu`` stays within
  [undrained value, bath value] when the first step is at least
  ``0.2 h^2 / D_c`` (and how far it undershoots for a much shorter step).
* ``bilayer``: the drained (``mu = 0``) equilibrium curvature of a free
  pNIPAM/pAAm strip against Timoshenko's bilayer formula with the drained
  plane-strain moduli ``E' = 4 G (lambda + G) / (lambda + 2 G)``
  (``lambda = dPi/dJ`` at the reference) and the free plane-strain swelling
  strain of pNIPAM as the mismatch; at two mesh sizes, for small mismatches
  (checked) and larger ones (reported). The strip bends with the ends down
  when cooled, so the FE curvature is negative and the formula gives its size.
"""

from __future__ import annotations

import numpy as np

from fea.fem.assembly import assemble, discretise
from fea.fem.material import (OMEGA, PAAM, PNIPAM, T_CURE_K, GelLayer, collective_diffusivity, confined_swelling_stretch,
                     free_swelling_J, mixing_pressure, solvent_content)
from fea.plants.hydrogel import HydrogelSettings, _setup, fit_curvature
from fea.fem.mesh import layered_rectangle
from fea.fem.newton import solve_step

__all__ = ["crank_series", "swell_layer", "free_swelling", "kinetics", "mass_conservation", "tangent_check",
           "oscillation", "run_all"]


def crank_series(t_over_tau: np.ndarray, terms: int = 200) -> np.ndarray:
    """Plane sheet, one face exposed, the other impermeable: fraction of the final uptake."""
    m = np.arange(terms)[:, None]
    t = np.atleast_1d(t_over_tau)
    return 1 - np.sum(8 / ((2 * m + 1) ** 2 * np.pi**2) * np.exp(-((2 * m + 1) ** 2) * np.pi**2 * t / 4), 0)


def _substrate_layer(H: float, layer: GelLayer, ny: int):
    mesh = layered_rectangle(H / 4, [H], nx=1, ny_per_layer=ny)
    disc = discretise(mesh, [layer])
    n = mesh.n_nodes
    top, bottom = mesh.boundaries["top"], mesh.boundaries["bottom"]
    top_v = mesh.vertex_of_node[top]
    # no lateral strain, a fixed base, the bath (mu = 0) on top, impermeable elsewhere
    fixed = np.unique(np.concatenate([2 * np.arange(n), 2 * bottom + 1, 2 * n + top_v[top_v >= 0]]))
    return mesh, disc, fixed, top


def swell_layer(H: float, layer: GelLayer, T_new_K: float, steps: int = 100, ny: int = 8):
    """Step the bath from T_cure to ``T_new_K`` at t = 0.

    Returns
    -------
    t_over_tau, fraction : ndarray, shape (steps + 1,)
        Time over ``tau = H^2 / D_c`` and ``(H(t) - H0) / (H_inf - H0)``.
    tau : float
        s.
    """
    mesh, disc, fixed, top = _substrate_layer(H, layer, ny)
    tau = H**2 / collective_diffusivity(T_new_K, layer)
    times = np.concatenate([[0.0], np.geomspace(2e-3 * tau, 2 * tau, steps)])
    U = np.zeros(mesh.n_dof)
    thickness = [H]
    for dt in np.diff(times):
        U = solve_step(disc, U, U, T_new_K, dt, fixed).U
        thickness.append(H + U[2 * top[0] + 1])
    lam_inf = confined_swelling_stretch(T_new_K, layer)
    return times / tau, (np.array(thickness) / H - 1) / (lam_inf - 1), tau


def free_swelling(temperatures_C=(20, 30, 41, 45, 50, 60, 65), nx: int = 2, ny: int = 2) -> list[dict]:
    """Volume ratio of a free pNIPAM block against the analytic root at each temperature."""
    mesh = layered_rectangle(4e-4, [2e-4], nx=nx, ny_per_layer=ny)
    disc = discretise(mesh, [PNIPAM])
    n = mesh.n_nodes
    corner, right = mesh.boundaries["left"][0], mesh.boundaries["bottom"][-1]
    fixed = np.concatenate([[2 * corner, 2 * corner + 1, 2 * right + 1], 2 * n + np.arange(mesh.n_vertices)])
    out = []
    for T_C in temperatures_C:
        T = T_C + 273.15
        U0 = np.zeros(mesh.n_dof)
        U = solve_step(disc, U0, U0, T, np.inf, fixed).U
        F = np.eye(2) + np.einsum("eai,eqaJ->eqiJ", U[disc.u_dofs].reshape(-1, 9, 2), disc.dN2)
        J = F[..., 0, 0] * F[..., 1, 1] - F[..., 0, 1] * F[..., 1, 0]
        fe = float((J * disc.dV).sum() / disc.dV.sum())
        analytic = free_swelling_J(T, PNIPAM)
        out.append({"T_C": float(T_C), "volume_ratio_fe": fe, "volume_ratio_analytic": analytic,
                    "rel_error": abs(fe / analytic - 1)})
    return out


def kinetics(H: float = 1e-4, step_K: float = 0.25, steps: int = 100, ny: int = 8) -> dict:
    """Thickness history against the plane-sheet series, and half-time scaling."""
    T = T_CURE_K - step_K
    t, frac, tau = swell_layer(H, PNIPAM, T, steps, ny)
    series = crank_series(t)

    def half_time(H_, layer):
        tt, ff, ta = swell_layer(H_, layer, T, max(40, steps // 2), ny)
        return float(np.interp(0.5, ff, tt)) * ta

    fast = GelLayer("pNIPAM x10 D", PNIPAM.shear_modulus_Pa, PNIPAM.chi_swollen, PNIPAM.chi_collapsed,
                    D_cold_m2_s=10 * PNIPAM.D_cold_m2_s, D_hot_m2_s=10 * PNIPAM.D_hot_m2_s)
    base = half_time(H, PNIPAM)
    return {
        "step_K": step_K, "tau_s": tau,
        "series": [{"t_over_tau": float(a), "fraction_fe": float(b), "fraction_series": float(c)}
                   for a, b, c in zip(t[::5], frac[::5], series[::5])],
        "max_abs_error": float(np.abs(frac - series).max()),
        "half_time_ratio_double_thickness": half_time(2 * H, PNIPAM) / base,
        "half_time_ratio_tenfold_diffusivity": base / half_time(H, fast),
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
    U = np.zeros(mesh.n_dof)
    inflow = 0.0
    for dt in np.geomspace(5.0, 500.0, steps):
        U_new = solve_step(disc, U, U, T, dt, fixed).U
        R, _ = assemble(disc, U_new, U, T, dt)
        inflow += dt * R[top_mu].sum()
        U = U_new
    F = np.eye(2) + np.einsum("eai,eqaJ->eqiJ", U[disc.u_dofs].reshape(-1, 9, 2), disc.dN2)
    gained = float(((solvent_content(F, PNIPAM) - solvent_content(np.eye(2), PNIPAM)) * disc.dV).sum())
    return {"solvent_gained_mol_per_m": gained, "integrated_flux_mol_per_m": float(inflow),
            "rel_error": abs(inflow / gained - 1)}


def tangent_check(states: int = 3, seed: int = 0) -> dict:
    """Largest relative difference between the assembled and the finite-difference tangent."""
    rng = np.random.default_rng(seed)
    mesh = layered_rectangle(4e-4, [1e-4, 1e-4], nx=2, ny_per_layer=1)
    disc = discretise(mesh, [PNIPAM, PAAM])
    n = mesh.n_nodes
    h = np.where(np.arange(mesh.n_dof) < 2 * n, 1e-10, 1e-4)  # m, J/mol
    body = np.array([0.0, -981.0])
    worst = 0.0
    for _ in range(states):
        U = np.zeros(mesh.n_dof)
        U[: 2 * n] = 0.03 * mesh.nodes.ravel() + 2e-6 * rng.normal(size=2 * n)
        U[2 * n:] = rng.normal(scale=100.0, size=mesh.n_vertices)
        U_prev = U + 1e-6 * rng.normal(size=mesh.n_dof)
        T, dt = 300.0 + 30.0 * rng.random(), 600.0
        K = assemble(disc, U, U_prev, T, dt, body)[1].toarray()
        fd = np.empty_like(K)
        for j in range(mesh.n_dof):
            d = np.zeros_like(U)
            d[j] = h[j]
            fd[:, j] = (assemble(disc, U + d, U_prev, T, dt, body)[0]
                        - assemble(disc, U - d, U_prev, T, dt, body)[0]) / (2 * h[j])
        worst = max(worst, float(np.abs(fd - K).max() / np.abs(K).max()))
    return {"states": states, "max_rel_error": worst}


def oscillation(ny: int = 8, first_step_factors=(0.25, 0.02), steps: int = 15) -> list[dict]:
    """Largest excursion of mu outside [undrained, bath], as a fraction of the jump, per first-step size."""
    H = 1e-4
    T = T_CURE_K - 1.0
    mesh, disc, fixed, _ = _substrate_layer(H, PNIPAM, ny)
    n = mesh.n_nodes
    mu_undrained = OMEGA * float(mixing_pressure(np.array(1.0), T, PNIPAM)[0])
    out = []
    for factor in first_step_factors:
        dt = factor * (H / ny) ** 2 / collective_diffusivity(T, PNIPAM)
        U = np.zeros(mesh.n_dof)
        worst = 0.0
        for _ in range(steps):
            U = solve_step(disc, U, U, T, dt, fixed).U
            mu = U[2 * n:]
            worst = max(worst, (mu_undrained - mu.min()) / abs(mu_undrained), mu.max() / abs(mu_undrained))
            dt *= 1.3
        out.append({"first_step_over_h2_per_Dc": factor, "max_excursion_fraction": float(worst)})
    return out


def drained_plane_strain_modulus(layer: GelLayer, T_K: float) -> float:
    """``E' = 4 G (lambda + G) / (lambda + 2 G)`` with the drained Lame constant ``lambda = dPi/dJ`` at ``J = 1``."""
    lam = float(mixing_pressure(np.array(1.0), T_K, layer)[1])
    G = layer.shear_modulus_Pa
    return 4 * G * (lam + G) / (lam + 2 * G)


def timoshenko_curvature(T_K: float, active_m: float, passive_m: float) -> float:
    """Size of Timoshenko's bilayer curvature (1/m) for the pNIPAM-on-pAAm mismatch at ``T_K``."""
    mismatch = np.sqrt(free_swelling_J(T_K, PNIPAM)) - 1.0  # pAAm does not swell
    m = passive_m / active_m
    n = drained_plane_strain_modulus(PAAM, T_K) / drained_plane_strain_modulus(PNIPAM, T_K)
    h = active_m + passive_m
    return float(abs(6 * mismatch * (1 + m) ** 2 / (h * (3 * (1 + m) ** 2 + (1 + m * n) * (m**2 + 1 / (m * n))))))


def drained_bilayer_curvature(T_K: float, nx: int, ny: int, length_m: float = 2e-3, thickness_m: float = 1e-4,
                              continuation_steps: int = 10) -> float:
    """FE equilibrium curvature of the free strip with ``mu = 0`` everywhere, by continuation in T."""
    settings = HydrogelSettings(problem="bilayer", nx=nx, ny_active=ny, ny_passive=ny, length_m=length_m,
                                active_thickness_m=thickness_m, passive_thickness_m=thickness_m)
    mesh, layers, fixed, _ = _setup(settings)
    disc = discretise(mesh, layers)
    n = mesh.n_nodes
    fixed = np.unique(np.concatenate([fixed, 2 * n + np.arange(mesh.n_vertices)]))
    free = np.setdiff1d(np.arange(mesh.n_dof), fixed)
    U, last = np.zeros(mesh.n_dof), np.zeros(mesh.n_dof)
    for T in np.linspace(T_CURE_K, T_K, continuation_steps + 1)[1:]:
        guess = U.copy()
        guess[free] += last[free]
        new = solve_step(disc, guess, U, T, np.inf, fixed, max_iterations=40).U
        last, U = new - U, new
    x = mesh.nodes + U[: 2 * n].reshape(n, 2)
    return fit_curvature(x[np.isclose(mesh.nodes[:, 1], thickness_m)])


def bilayer(small_steps_K=(0.5, 1.0, 2.0), large_C=(41.0, 30.0), meshes=((16, 2), (32, 4))) -> list[dict]:
    """Drained bilayer curvature against Timoshenko (see module docstring)."""
    out = []
    for T_K, small in [(T_CURE_K - d, True) for d in small_steps_K] + [(c + 273.15, False) for c in large_C]:
        reference = timoshenko_curvature(T_K, 1e-4, 1e-4)
        for nx, ny in meshes:
            steps = 10 if small else 60
            fe = drained_bilayer_curvature(T_K, nx, ny, continuation_steps=steps)
            out.append({"T_C": T_K - 273.15, "mesh": [nx, ny], "small_mismatch": small, "curvature_fe_1_per_m": fe,
                        "curvature_timoshenko_1_per_m": -reference, "rel_error": abs(abs(fe) / reference - 1)})
    return out


def run_all() -> dict:
    """Every available check at its full setting."""
    return {"free_swelling": free_swelling(), "kinetics": kinetics(), "mass_conservation": mass_conservation(),
            "tangent_check": tangent_check(), "oscillation": oscillation(), "bilayer": bilayer()}
