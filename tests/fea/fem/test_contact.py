import numpy as np
import pytest

from fea.fem.assembly import assemble, discretise
from fea.fem.contact import FloorContact, contact_statistics, floor_kernel, floor_tractions
from fea.fem.material import PNIPAM, T_CURE_K
from fea.fem.mesh import layered_rectangle
from fea.fem.newton import solve_step

RHO_G = 100.0 * 9.81  # N/m^3, gravity less buoyancy (DESIGN 5.1)


def _block(nx=4, ny=2, length=4e-4, thickness=1e-4):
    mesh = layered_rectangle(length, [thickness], nx, ny)
    disc = discretise(mesh, [PNIPAM], kinematics="plane_strain")
    fixed = disc.dofs.mu_dof(np.arange(mesh.n_vertices))  # the bath everywhere, mu = 0
    return mesh, disc, fixed


def test_floor_tangent_matches_finite_differences(rng):
    mesh, disc, _ = _block(nx=2, ny=1)
    contact = FloorContact(smoothing_m=1e-8, slip_scale_m=1e-8)
    kernel = floor_kernel(mesh, contact, disc.elem_dofs.shape[1])
    U = np.zeros(disc.n_dof)
    U[1: 2 * mesh.n_nodes: 2] = -2e-8 + 2e-8 * rng.random(mesh.n_nodes)  # around the floor, some penetrating
    U_prev = U.copy()
    U_prev[0: 2 * mesh.n_nodes: 2] = 3e-8 * rng.normal(size=mesh.n_nodes)  # slips of both signs
    dt = 100.0

    def floor_part(V, tangent=False):  # the floor's share of the assembled residual and tangent
        R1, K1 = assemble(disc, V, U_prev, T_CURE_K, dt, kernels=(kernel,), tangent=tangent)
        R0, K0 = assemble(disc, V, U_prev, T_CURE_K, dt, tangent=tangent)
        return R1 - R0, (K1 - K0).toarray() if tangent else None

    _, K = floor_part(U, tangent=True)
    h = 1e-11
    columns = 2 * mesh.boundaries["bottom"][:, None] + np.array([0, 1])
    for j in columns.ravel():
        dU = np.zeros_like(U)
        dU[j] = h
        fd = (floor_part(U + dU)[0] - floor_part(U - dU)[0]) / (2 * h)
        assert np.abs(fd - K[:, j]).max() <= 1e-6 * np.abs(K).max(), j
    assert np.abs(K[np.ix_(columns[:, 0], columns[:, 1])]).max() > 0  # friction depends on the normal traction
    assert not np.allclose(K, K.T, atol=1e-6 * np.abs(K).max())  # ... so the floor's tangent is unsymmetric


def test_tractions_are_coulomb_with_a_drag_above_the_floor_limit():
    contact = FloorContact()
    g = np.array([-1e-9, 0.0, 5e-9])
    p, *_ = floor_tractions(contact, g, np.zeros(3), 1.0)
    assert p[0] == pytest.approx(1e9 * 1e-9, rel=1e-3)  # k_n times the penetration, past the smoothing
    assert p[2] < 1e-20  # 50 smoothing widths above the floor: nothing
    p, _, t, _, _ = floor_tractions(contact, np.full(3, -1e-9), np.array([1e-5, -1e-5, 1e-4]), 10.0)
    # slips far above s_0 = 1e-8 m: Coulomb's mu p plus the drag p v / v_d (v_d = 1e-5 m/s, v = slip / 10 s)
    assert t[0] == pytest.approx(-p[0] * (0.1 + 1e-6 / 1e-5), rel=1e-6) and t[1] == pytest.approx(-t[0], rel=1e-12)
    assert t[2] == pytest.approx(-p[2] * (0.1 + 1e-5 / 1e-5), rel=1e-6)
    _, _, t_stick, _, _ = floor_tractions(contact, np.array([-1e-9]), np.array([1e-8]), 1e6)
    assert t_stick[0] == pytest.approx(-p[0] * 0.1 / np.sqrt(2), rel=1e-5)  # at s = s_0: 1/sqrt(2) of Coulomb
    _, _, t_drained, _, _ = floor_tractions(contact, np.array([-1e-9]), np.array([1e-6]), np.inf)
    assert t_drained[0] == 0.0


def _pull(b_x, steps, dt):
    mesh, disc, fixed = _block()
    contact = FloorContact()
    kernel = floor_kernel(mesh, contact, disc.elem_dofs.shape[1])
    body = np.array([b_x, -RHO_G])
    U = np.zeros(disc.n_dof)
    history = [U]
    for _ in range(steps):
        U = solve_step(disc, U, U, T_CURE_K, dt, fixed, body_force=body, kernels=(kernel,)).U
        history.append(U)
    ux = np.array([h[0: 2 * mesh.n_nodes: 2].mean() for h in history])
    stats = contact_statistics(mesh, contact, history[-1], history[-2], dt, kernel)
    return ux, stats


def test_a_block_under_a_pull_below_mu_n_creeps_only_at_the_regularisation_scale():
    ux, stats = _pull(0.5 * 0.1 * RHO_G, steps=10, dt=100.0)
    # once the elastic shear has settled, the regularised law slips s_0 r / sqrt(1 - r^2) per step at
    # load ratio r = 0.5: 0.577 s_0 (s_0 = 1e-10 m); the whole motion stays at the regularisation scale
    s0 = FloorContact().slip_scale_m
    assert np.diff(ux)[-1] == pytest.approx(s0 * 0.5 / np.sqrt(0.75), rel=0.01)
    assert 0 < ux[-1] < 20 * s0
    assert stats["contact_length_m"] == pytest.approx(4e-4, rel=0.05)  # nodal points: plus the side corners
    assert stats["normal_force_N_per_m"] == pytest.approx(RHO_G * 4e-4 * 1e-4, rel=1e-3)  # it carries the weight
    assert stats["friction_force_N_per_m"] == pytest.approx(-0.5 * 0.1 * RHO_G * 4e-8, rel=1e-3)
    assert stats["sliding_fraction"] == 0.0


def test_a_block_under_a_pull_above_mu_n_slides_at_the_speed_of_the_force_balance():
    b_x, dt = 2 * 0.1 * RHO_G, 10.0
    ux, stats = _pull(b_x, steps=6, dt=dt)
    speed = 1e-5 * (b_x / RHO_G - 0.1)  # pull = N (mu + v / v_d): 1e-6 m/s
    v = np.diff(ux[1:]) / dt
    np.testing.assert_allclose(v, speed, rtol=1e-3)
    assert stats["sliding_fraction"] == 1.0
