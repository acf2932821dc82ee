import numpy as np
import pytest

from fea.fem.assembly import assemble, discretise
from fea.fem.contact import (FloorContact, floor_kernel, friction_resistance, normal_traction,
                              rigid_balance_shift)
from fea.fem.material import PNIPAM, T_CURE_K
from fea.fem.mesh import layered_rectangle
from fea.fem.newton import solve_step

RHO_G = 100.0 * 9.81  # N/m^3, gravity less buoyancy (docs/design.md, section 5.1)


def _block(nx=4, ny=2, length=4e-4, thickness=1e-4):
    mesh = layered_rectangle(length, [thickness], nx, ny)
    disc = discretise(mesh, [PNIPAM], kinematics="plane_strain")
    fixed = disc.dofs.mu_dof(np.arange(mesh.n_vertices))  # the bath everywhere, mu = 0
    return mesh, disc, fixed


@pytest.mark.parametrize("bath_drag, points", [(0.0, 3), (1e3, 3), (1e3, 5)])
def test_floor_tangent_matches_finite_differences(rng, bath_drag, points):
    mesh, disc, _ = _block(nx=2, ny=1)
    contact = FloorContact(smoothing_m=1e-8, bath_drag_Pa_s_per_m=bath_drag, points_per_edge=points)
    kernel = floor_kernel(mesh, contact, disc.elem_dofs.shape[1])
    U_prev = np.zeros(disc.n_dof)
    U_prev[0: 2 * mesh.n_nodes: 2] = 1e-7 * rng.normal(size=mesh.n_nodes)  # around the stick limit s_e = 5e-8 m
    kernel.reset(U_prev)
    U_prev[1: 2 * mesh.n_nodes: 2] = 1e-8 * rng.normal(size=mesh.n_nodes)  # the drag sees the velocity
    U = np.zeros(disc.n_dof)
    U[1: 2 * mesh.n_nodes: 2] = -2e-8 + 2e-8 * rng.random(mesh.n_nodes)  # around the floor, some penetrating
    dt = 100.0
    stats = kernel.statistics(U, dt)
    assert 0 < stats["sliding_fraction"] < 1  # elastic slips of both signs, some at the limit, some below
    # per group of edges, the figures partition the whole floor's
    groups = rng.integers(0, 3, size=len(kernel.edges.dS))
    parts = kernel.statistics(U, dt, edge_groups=groups, n_groups=3)["groups"]
    for key in ("contact_length_m", "normal_force_N_per_m", "friction_force_N_per_m"):
        assert sum(part[key] for part in parts) == pytest.approx(stats[key], rel=1e-12)
    slid = sum(part["sliding_fraction"] * part["contact_length_m"] for part in parts)
    assert slid == pytest.approx(stats["sliding_fraction"] * stats["contact_length_m"], rel=1e-12)
    with pytest.raises(ValueError, match=r"edge_groups has shape \(2,\); expected \(\d+,\)"):
        kernel.statistics(U, dt, edge_groups=np.zeros(2, dtype=int), n_groups=1)

    def floor_part(V, tangent=False):  # the floor's share of the assembled residual and tangent
        R1, K1 = assemble(disc, V, U_prev, T_CURE_K, dt, kernels=(kernel,), tangent=tangent)
        R0, K0 = assemble(disc, V, U_prev, T_CURE_K, dt, tangent=tangent)
        return R1 - R0, (K1 - K0).toarray() if tangent else None

    _, K = floor_part(U, tangent=True)
    h = 1e-12
    columns = 2 * mesh.boundaries["bottom"][:, None] + np.array([0, 1])
    top = 2 * mesh.boundaries["top"][:, None] + np.array([0, 1])  # off the floor: only the drag
    for j in np.concatenate([columns.ravel(), top.ravel()[:2]]):
        dU = np.zeros_like(U)
        dU[j] = h
        fd = (floor_part(U + dU)[0] - floor_part(U - dU)[0]) / (2 * h)
        assert np.abs(fd - K[:, j]).max() <= 1e-5 * np.abs(K).max(), j
    assert np.abs(K[np.ix_(columns[:, 0], columns[:, 1])]).max() > 0  # friction depends on the normal traction
    assert not np.allclose(K, K.T, atol=1e-6 * np.abs(K).max())  # ... so the floor's tangent is unsymmetric
    assert (np.abs(K[:, top.ravel()]).max() > 0) == (bath_drag > 0)


@pytest.mark.parametrize("bath_drag, points, dt", [(0.0, 3, 100.0), (1e3, 5, 100.0), (1e3, 5, np.inf)])
def test_the_compiled_floor_terms_equal_the_numpy_reference(rng, bath_drag, points, dt):
    mesh, disc, _ = _block(nx=3, ny=2)
    contact = FloorContact(smoothing_m=1e-8, bath_drag_Pa_s_per_m=bath_drag, points_per_edge=points)
    kernel = floor_kernel(mesh, contact, disc.elem_dofs.shape[1])
    U_prev = np.zeros(disc.n_dof)
    U_prev[: 2 * mesh.n_nodes] = 1e-7 * rng.normal(size=2 * mesh.n_nodes)
    kernel.reset(U_prev)
    U = U_prev.copy()
    U[1: 2 * mesh.n_nodes: 2] = -2e-8 + 2e-8 * rng.random(mesh.n_nodes)  # around the floor, some penetrating
    U[0: 2 * mesh.n_nodes: 2] += 1e-7 * rng.normal(size=mesh.n_nodes)  # slips on both sides of the stick limit
    for tangent in (False, True):
        R, K = kernel(disc, U, U_prev, T_CURE_K, dt, tangent)
        R_ref, K_ref = kernel.reference(disc, U, U_prev, T_CURE_K, dt, tangent)
        assert np.abs(R).max() > 0
        np.testing.assert_allclose(R, R_ref, rtol=1e-12, atol=1e-12 * np.abs(R_ref).max())
        if tangent:
            np.testing.assert_allclose(K, K_ref, rtol=1e-12, atol=1e-12 * np.abs(K_ref).max())
        else:
            assert K is None and K_ref is None
    # the balance's points (compiled) against the NumPy ones
    from fea.fem.compiled_floor import floor_points

    y, ux, dux, p = floor_points(kernel._X, U, U_prev, kernel.edges.nodes, kernel.edges.N, contact.stiffness_Pa_per_m,
                                 contact.smoothing_m)
    y_ref, ux_ref = kernel._points(U)
    for got, ref in ((y, y_ref), (ux, ux_ref), (dux, kernel._point_moves(U, U_prev)[0])):
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-15 * np.abs(ref).max())
    np.testing.assert_allclose(p, normal_traction(contact, y_ref)[0], rtol=1e-13)


def test_normal_penalty_and_the_friction_return_mapping():
    contact = FloorContact()
    p, _ = normal_traction(contact, np.array([-1e-9, 0.0, 5e-9]))
    assert p[0] == pytest.approx(1e9 * 1e-9, rel=1e-3)  # k_n times the penetration, past the smoothing
    assert p[2] < 1e-20  # 50 smoothing widths above the floor: nothing
    mu, s_e, dt = 0.1, 5e-8, 10.0
    c = 1 / (1e-5 * dt)  # 1 / (v_d dt)
    p = np.full(4, 2.0)
    e = np.array([2e-8, -2e-8, 1e-6, -1e-6])  # below the stick limit s_e, and far above
    tau, _, _, move = friction_resistance(contact, p, e, dt)
    np.testing.assert_allclose(tau[:2], mu * p[:2] * e[:2] / s_e, rtol=1e-14)  # stick: a spring, no anchor move
    np.testing.assert_array_equal(move[:2], 0.0)
    gamma = mu * (1e-6 - s_e) / (mu + c * s_e)  # slip: the anchor moves, tau = p (mu + c dgamma)
    np.testing.assert_allclose(move[2:], [gamma, -gamma], rtol=1e-12)
    np.testing.assert_allclose(tau[2:], [2.0 * (mu + c * gamma), -2.0 * (mu + c * gamma)], rtol=1e-12)
    # the rounded transition (d = 0.1): at the limit, d (1 - g) / 4 below it; its ends join the branches
    g = c * s_e / (mu + c * s_e)
    at = friction_resistance(contact, np.full(3, 2.0), s_e * np.array([0.9, 1.0, 1.1]), dt)[0]
    np.testing.assert_allclose(at, mu * 2.0 * np.array([0.9, 1 - 0.1 * (1 - g) / 4, 1 + g * 0.1]), rtol=1e-12)
    assert not friction_resistance(contact, p, e, np.inf)[0].any()


def _pull(b_x, steps, dt, bath_drag=0.0, points=3):
    mesh, disc, fixed = _block()
    contact = FloorContact(bath_drag_Pa_s_per_m=bath_drag, points_per_edge=points)
    kernel = floor_kernel(mesh, contact, disc.elem_dofs.shape[1])
    body = np.array([b_x, -RHO_G])
    U = np.zeros(disc.n_dof)
    kernel.reset(U)
    history = [U]
    for _ in range(steps):
        U = solve_step(disc, U, U, T_CURE_K, dt, fixed, body_force=body, kernels=(kernel,)).U
        stats = kernel.statistics(U, dt)
        kernel.accept(U, dt)
        history.append(U)
    bottom = 2 * mesh.boundaries["bottom"]
    return np.array([h[bottom].mean() for h in history]), stats


@pytest.mark.parametrize("points", [3, 5])
def test_a_block_under_a_pull_below_mu_n_settles_and_does_not_creep(points):
    ux, stats = _pull(0.5 * 0.1 * RHO_G, steps=10, dt=100.0, points=points)
    # the bottom shears elastically on its stick springs (slip below s_e) and then holds: no creep, where
    # a slip-rate regularisation creeps 0.58 s_0 per step at this load (5.8 nm at s_0 = 1e-8 m)
    s_e = FloorContact().stick_slip_m
    assert 0.3 * s_e < ux[1] < s_e  # half the limit on average, with the Poisson spread of the bottom
    assert np.abs(np.diff(ux[1:])).max() <= 1e-6 * s_e
    assert stats["contact_length_m"] == pytest.approx(4e-4, rel=0.05)  # nodal points: plus the side corners
    assert stats["normal_force_N_per_m"] == pytest.approx(RHO_G * 4e-4 * 1e-4, rel=1e-3)  # it carries the weight
    assert stats["friction_force_N_per_m"] == pytest.approx(-0.5 * 0.1 * RHO_G * 4e-8, rel=1e-3)


@pytest.mark.parametrize("points", [3, 5])
def test_a_block_under_a_pull_above_mu_n_slides_at_the_speed_of_the_force_balance(points):
    b_x, dt = 2 * 0.1 * RHO_G, 10.0
    ux, stats = _pull(b_x, steps=6, dt=dt, points=points)
    speed = 1e-5 * (b_x / RHO_G - 0.1)  # pull = N (mu + v / v_d): 1e-6 m/s
    v = np.diff(ux[1:]) / dt
    np.testing.assert_allclose(v, speed, rtol=1e-3)
    assert stats["sliding_fraction"] == 1.0


def test_the_bath_drag_slows_a_sliding_block_by_its_share_of_the_force_balance():
    b_x, dt, c = 2 * 0.1 * RHO_G, 10.0, 4000.0
    ux, stats = _pull(b_x, steps=6, dt=dt, bath_drag=c)
    area, perimeter = 4e-4 * 1e-4, 2 * (4e-4 + 1e-4)
    N = RHO_G * area  # N/m: the weight on the floor
    # pull = mu N + N v / v_d + c P v: the drag acts on the whole surface, all of it moving at v
    speed = (b_x * area - 0.1 * N) / (N / 1e-5 + c * perimeter)
    assert speed < 0.6 * 1e-5 * (b_x / RHO_G - 0.1)  # the drag is a real share here: about half
    v = np.diff(ux[2:]) / dt  # the first step starts the motion
    np.testing.assert_allclose(v, speed, rtol=1e-3)
    assert stats["sliding_fraction"] == 1.0


def test_rigid_balance_shift_solves_the_net_friction_balance(rng):
    from scipy.optimize import brentq

    contact = FloorContact()
    p = 2.0 * rng.random(30)
    e = 6e-8 * rng.normal(size=30)  # elastic slips around the stick limit s_e = 5e-8 m
    weight = 1e-5 * (1 + rng.random(30))
    dt = 50.0
    mu, s_e, c = 0.1, 5e-8, 1.0 / (1e-5 * dt)

    def resistance(dx):  # the law written out here: the lower of the stick and slip lines, rounded
        total = 0.0
        for p_i, e_i, w_i in zip(p, e + dx, weight):
            x, g = abs(e_i) / s_e, c * s_e / (mu + c * s_e)  # elastic slip ratio, slip-line slope
            if x <= 0.9:
                f = x
            elif x >= 1.1:
                f = 1 + g * (x - 1)
            else:  # the quadratic joining x at 0.9 and 1 + g (x - 1) at 1.1 with their slopes
                f = x - (x - 0.9) ** 2 * (1 - g) / 0.4
            total += w_i * np.sign(e_i) * mu * p_i * f
        return total

    for pull in (0.0, 0.3 * mu * float(weight @ p), -2.0 * mu * float(weight @ p)):
        dx = rigid_balance_shift(contact, p, e, weight, dt, pull)
        reference = brentq(lambda d: resistance(d) - pull, -1e-3, 1e-3, xtol=1e-22, rtol=1e-15)
        assert dx == pytest.approx(reference, abs=1e-14)
        # a further resistance linear in the shift (the bath's drag) moves the root
        drag = (0.5 * mu * float(weight @ p), 0.2 * mu * float(weight @ p) / s_e)
        dx = rigid_balance_shift(contact, p, e, weight, dt, pull, drag)
        reference = brentq(lambda d: resistance(d) + drag[0] + drag[1] * d - pull, -1e-3, 1e-3, xtol=1e-22,
                           rtol=1e-15)
        assert dx == pytest.approx(reference, abs=1e-14)
    assert rigid_balance_shift(contact, p, e, weight, np.inf, 0.0) == 0.0  # no friction in a drained solve
    assert rigid_balance_shift(contact, np.zeros(30), e, weight, dt, 0.0) == 0.0  # nothing touches


@pytest.mark.parametrize("bath_drag", [0.0, 1e5])
def test_the_floor_kernel_balance_zeroes_the_net_horizontal_residual(rng, bath_drag):
    mesh, disc, _ = _block(nx=3, ny=1)
    kernel = floor_kernel(mesh, FloorContact(bath_drag_Pa_s_per_m=bath_drag), disc.elem_dofs.shape[1])
    U = np.zeros(disc.n_dof)
    U[1: 2 * mesh.n_nodes: 2] = -1e-9 * rng.random(mesh.n_nodes)
    U_prev = U.copy()
    kernel.reset(U_prev)
    U_prev[0: 2 * mesh.n_nodes: 2] = -2e-7  # the body moved since: the drag resists the move
    U[0: 2 * mesh.n_nodes: 2] = 5e-8 * rng.normal(size=mesh.n_nodes)
    pull = 0.02 * RHO_G * 4e-8  # N/m: a fifth of mu N on the block (4e-4 m x 1e-4 m)
    V = kernel.balance(U, U_prev, 20.0, np.array([pull, -RHO_G * 4e-8]))
    shift = V[0: 2 * mesh.n_nodes: 2] - U[0: 2 * mesh.n_nodes: 2]
    assert np.ptp(shift) <= 1e-12 * np.abs(shift).max()  # rigid
    np.testing.assert_array_equal(V[1: 2 * mesh.n_nodes: 2], U[1: 2 * mesh.n_nodes: 2])  # in x only
    R, _ = assemble(disc, V, U_prev, T_CURE_K, 20.0, kernels=(kernel,), tangent=False)
    R0, _ = assemble(disc, V, U_prev, T_CURE_K, 20.0, tangent=False)
    resistance = (R - R0)[0: 2 * mesh.n_nodes: 2].sum()  # the floor's rows: minus the net friction force
    assert resistance == pytest.approx(pull, rel=1e-8)  # ... which the dead load's rows (-pull) cancel
    if bath_drag:  # with friction and drag both sizeable
        v = (V - U_prev)[0: 2 * mesh.n_nodes: 2].mean() / 20.0
        assert 0.05 * pull < bath_drag * 2 * (4e-4 + 1e-4) * abs(v) < 20 * pull


@pytest.mark.parametrize("bath_drag", [0.0, 1e5])
def test_the_compiled_balance_is_the_numpy_balance(rng, bath_drag):
    """FloorKernel.balance (one compiled call) against balance_reference (NumPy and rigid_balance_shift)."""
    mesh, disc, _ = _block(nx=4, ny=1)
    kernel = floor_kernel(mesh, FloorContact(bath_drag_Pa_s_per_m=bath_drag), disc.elem_dofs.shape[1])
    for trial in range(5):
        U = np.zeros(disc.n_dof)
        U[1: 2 * mesh.n_nodes: 2] = 2e-9 * rng.normal(size=mesh.n_nodes)  # some points off the floor
        U_prev = U.copy()
        U_prev[0: 2 * mesh.n_nodes: 2] = 1e-7 * rng.normal(size=mesh.n_nodes)
        kernel.reset(U_prev)
        U[0: 2 * mesh.n_nodes: 2] = 1e-7 * rng.normal(size=mesh.n_nodes)
        force = np.array([(trial - 2) * 0.03 * RHO_G * 4e-8, -RHO_G * 4e-8])
        V = kernel.balance(U, U_prev, 30.0, force)
        W = kernel.balance_reference(U, U_prev, 30.0, force)
        shift = (W - U)[0]
        assert abs(shift) > 1e-10  # a real shift, not the trivial zero
        np.testing.assert_allclose(V - U, W - U, rtol=0, atol=1e-12 * abs(shift))
    U_far = U.copy()
    U_far[1: 2 * mesh.n_nodes: 2] = 1e-3  # nothing touches: no shift
    assert np.array_equal(kernel.balance(U_far, U_prev, 30.0, force), U_far)


def test_contact_points_per_edge_must_be_a_lobatto_rule():
    with pytest.raises(ValueError, match=r"points_per_edge = 4; expected one of \[3, 5, 7, 9\]"):
        FloorContact(points_per_edge=4)


def test_a_step_with_friction_needs_the_anchors():
    mesh, disc, _ = _block(nx=1, ny=1)
    kernel = floor_kernel(mesh, FloorContact(), disc.elem_dofs.shape[1])
    U = np.zeros(disc.n_dof)
    kernel(disc, U, U, T_CURE_K, np.inf, False)  # a drained solve has no friction: no anchors needed
    with pytest.raises(RuntimeError, match=r"reset\(U\) must set the friction anchors"):
        kernel(disc, U, U, T_CURE_K, 10.0, False)


def test_friction_derivatives_match_finite_differences_in_every_regime():
    contact = FloorContact()
    p = np.full(7, 2.0)
    ratio = np.array([0.5, 0.92, 0.99, 1.0, 1.05, 1.09, 3.0])  # stick, the rounded transition, slip
    e = ratio * 5e-8 * np.array([1, -1, 1, -1, 1, -1, 1])
    dt = 30.0
    tau, dtau_de, dtau_dp, _ = friction_resistance(contact, p, e, dt)
    he, hp = 1e-6 * np.abs(e), 1e-7 * p
    fd_e = (friction_resistance(contact, p, e + he, dt)[0] - friction_resistance(contact, p, e - he, dt)[0]) / (2 * he)
    fd_p = (friction_resistance(contact, p + hp, e, dt)[0] - friction_resistance(contact, p - hp, e, dt)[0]) / (2 * hp)
    np.testing.assert_allclose(dtau_de, fd_e, rtol=1e-5)
    np.testing.assert_allclose(dtau_dp, fd_p, rtol=1e-5)


def test_the_compiled_net_friction_is_the_sum_of_the_return_mapping(rng):
    from fea.fem.compiled_floor import net_friction

    contact, dt = FloorContact(), 100.0
    beta = 1.0 / (contact.drag_velocity_m_s * dt)
    gamma = beta * contact.stick_slip_m / (contact.friction_coefficient + beta * contact.stick_slip_m)
    p, e, w = rng.random(200), 1e-7 * rng.normal(size=200), rng.random(200)  # stick, fillet and slip points
    for shift in (0.0, 3e-8, -2e-7):
        tau, dtau_de, _, _ = friction_resistance(contact, p, e + shift, dt)
        force, stiffness = net_friction(p, e, w, shift, contact.friction_coefficient, contact.stick_slip_m,
                                        contact.stick_smoothing, gamma)
        assert force == pytest.approx(w @ tau, rel=1e-12)
        assert stiffness == pytest.approx(w @ dtau_de, rel=1e-12)


@pytest.mark.parametrize("points", [3, 5, 7, 9])
def test_lobatto_rules_integrate_polynomials_of_degree_2n_minus_3_exactly(points):
    from fea.fem.contact import LOBATTO

    t, w = LOBATTO[points]
    assert t[0] == -1.0 and t[-1] == 1.0 and np.all(np.diff(t) > 0)  # the edge's end nodes are points
    for k in range(2 * points - 2):  # int_{-1}^{1} t^k dt = 2 / (k + 1) for even k, 0 for odd
        assert (w * t**k).sum() == pytest.approx(2.0 / (k + 1) if k % 2 == 0 else 0.0, abs=1e-14)
    k = 2 * points - 2  # one degree more is not exact
    assert abs((w * t**k).sum() - 2.0 / (k + 1)) > 1e-6
