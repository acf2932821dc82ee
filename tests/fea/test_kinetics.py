"""Transient swelling of a layer bonded to a rigid, impermeable base (issue 5, fast version)."""

import numpy as np
import pytest

from fea.assembly import discretise
from fea.gel import PNIPAM, T_CURE_K, GelLayer, collective_diffusivity, confined_swelling_stretch
from fea.mesh import layered_rectangle
from fea.newton import solve_step


def crank_series(t_over_tau: np.ndarray, terms: int = 200) -> np.ndarray:
    """Plane sheet, one face exposed, the other impermeable: fraction of the final uptake (Crank 4.18)."""
    m = np.arange(terms)[:, None]
    return 1 - np.sum(8 / ((2 * m + 1) ** 2 * np.pi**2) * np.exp(-((2 * m + 1) ** 2) * np.pi**2 * t_over_tau / 4), 0)


def swell_layer(H, layer, T_new, steps=60, ny=8):
    """Step the bath from T_cure to T_new; return t / tau, normalised thickness change and tau."""
    mesh = layered_rectangle(H / 4, [H], nx=1, ny_per_layer=ny)
    disc = discretise(mesh, [layer])
    n = mesh.n_nodes
    top, bottom = mesh.boundaries["top"], mesh.boundaries["bottom"]
    top_v = mesh.vertex_of_node[top]
    # no lateral strain, a fixed base, the bath (mu = 0) on top, impermeable elsewhere
    fixed = np.unique(np.concatenate([2 * np.arange(n), 2 * bottom + 1, 2 * n + top_v[top_v >= 0]]))
    tau = H**2 / collective_diffusivity(T_new, layer)
    times = np.concatenate([[0.0], np.geomspace(2e-3 * tau, 2 * tau, steps)])
    U = np.zeros(mesh.n_dof)
    thickness = [H]
    for dt in np.diff(times):
        U = solve_step(disc, U, U, T_new, dt, fixed).U
        thickness.append(H + U[2 * top[0] + 1])
    lam_inf = confined_swelling_stretch(T_new, layer)
    return times / tau, (np.array(thickness) / H - 1) / (lam_inf - 1), tau


def test_thickness_follows_the_plane_sheet_series():
    # a small step (0.25 K) keeps the linearised series valid; 1 K gives 0.02 (nonlinear D_c)
    t, frac, _ = swell_layer(1e-4, PNIPAM, T_CURE_K - 0.25, steps=100)
    err = np.abs(frac - crank_series(t))
    assert err.max() < 0.02, err.max()
    assert frac[-1] == pytest.approx(crank_series(t[-1:])[0], abs=5e-3)


def half_time(t, frac, tau):
    return float(np.interp(0.5, frac, t)) * tau


def test_half_time_scales_with_thickness_squared_and_inverse_diffusivity():
    base = half_time(*swell_layer(1e-4, PNIPAM, T_CURE_K - 1.0, steps=40))
    thick = half_time(*swell_layer(2e-4, PNIPAM, T_CURE_K - 1.0, steps=40))
    fast_layer = GelLayer("fast", PNIPAM.shear_modulus_Pa, PNIPAM.chi_swollen, PNIPAM.chi_collapsed,
                          D_cold_m2_s=1e-10, D_hot_m2_s=1e-9)
    fast = half_time(*swell_layer(1e-4, fast_layer, T_CURE_K - 1.0, steps=40))
    assert thick / base == pytest.approx(4.0, rel=0.05)
    assert base / fast == pytest.approx(10.0, rel=0.05)


def test_solvent_gained_equals_the_integrated_boundary_flux():
    from fea.assembly import assemble
    from fea.gel import solvent_content

    H = 1e-4
    mesh = layered_rectangle(H / 2, [H], nx=2, ny_per_layer=4)
    disc = discretise(mesh, [PNIPAM])
    n = mesh.n_nodes
    top, bottom = mesh.boundaries["top"], mesh.boundaries["bottom"]
    top_mu = 2 * n + mesh.vertex_of_node[top][mesh.vertex_of_node[top] >= 0]
    # a free base in x (one node pinned): the layer may also strain sideways
    fixed = np.unique(np.concatenate([[2 * bottom[0]], 2 * bottom + 1, top_mu]))
    T = T_CURE_K - 3.0
    U = np.zeros(mesh.n_dof)
    inflow = 0.0
    for dt in np.geomspace(5.0, 500.0, 12):
        U_new = solve_step(disc, U, U, T, dt, fixed).U
        R, _ = assemble(disc, U_new, U, T, dt)
        inflow += dt * R[top_mu].sum()  # the reactions at the bath vertices: solvent entering per unit time
        U = U_new
    F = np.eye(2) + np.einsum("eai,eqaJ->eqiJ", U[disc.u_dofs].reshape(-1, 9, 2), disc.dN2)
    gained = float(((solvent_content(F, PNIPAM) - solvent_content(np.eye(2), PNIPAM)) * disc.dV).sum())
    assert gained > 0
    assert inflow == pytest.approx(gained, rel=1e-8)


@pytest.mark.parametrize("ny", [8, 16])
def test_no_spurious_oscillation_above_the_minimum_step(ny):
    """After a sudden bath change mu stays within [mu_undrained, 0] to 1 % of the jump.

    This holds when the first step is at least 0.2 h^2 / D_c (h: element size through
    the thickness); much shorter first steps leave the diffusion boundary layer thinner
    than one element and mu undershoots (22 % at 0.02 h^2 / D_c). The adaptive time
    stepper must respect this lower bound.
    """
    from fea.gel import OMEGA, mixing_pressure

    H = 1e-4
    T = T_CURE_K - 1.0
    mesh = layered_rectangle(H / 4, [H], nx=1, ny_per_layer=ny)
    disc = discretise(mesh, [PNIPAM])
    n = mesh.n_nodes
    top, bottom = mesh.boundaries["top"], mesh.boundaries["bottom"]
    top_v = mesh.vertex_of_node[top]
    fixed = np.unique(np.concatenate([2 * np.arange(n), 2 * bottom + 1, 2 * n + top_v[top_v >= 0]]))
    mu_undrained = OMEGA * float(mixing_pressure(np.array(1.0), T, PNIPAM)[0])
    dt = 0.25 * (H / ny) ** 2 / collective_diffusivity(T, PNIPAM)
    U = np.zeros(mesh.n_dof)
    for _ in range(15):
        U = solve_step(disc, U, U, T, dt, fixed).U
        mu = U[2 * n:]
        assert mu.min() >= mu_undrained - 0.01 * abs(mu_undrained)
        assert mu.max() <= 0.01 * abs(mu_undrained)
        dt *= 1.3
    assert mu.min() > 0.9 * mu_undrained  # the test saw the potential move
