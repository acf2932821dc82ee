from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from fea.fem.assembly import assemble, deformation_gradient, discretise
from fea.fem.newton import solve_step
from fea.fem.material import PAAM, PNIPAM, free_swelling_J, solvent_content
from fea.fem.mesh import layered_rectangle


@pytest.fixture(scope="module")
def bilayer():
    mesh = layered_rectangle(4e-4, [1e-4, 1e-4], nx=2, ny_per_layer=1)
    return discretise(mesh, [PNIPAM, PAAM])


def _random_mesh_state(m, rng, scale=0.02):
    U = np.zeros(m.n_dof)
    U[: 2 * m.n_nodes] = scale * 1e-4 * rng.normal(size=2 * m.n_nodes) + 0.03 * m.nodes.ravel()
    U[2 * m.n_nodes:] = rng.normal(scale=100.0, size=m.n_vertices)
    return U


def finite_difference_tangent(disc, U, U_prev, T_K, dt_s, body):
    """Central differences of the residual: 1e-10 m for displacements, 1e-4 J/mol for mu, 1e-7 for the stretch."""
    h = np.choose(disc.dofs.kind(), [1e-10, 1e-4, 1e-7])
    fd = np.empty((disc.n_dof, disc.n_dof))
    for j in range(disc.n_dof):
        dU = np.zeros_like(U)
        dU[j] = h[j]
        fd[:, j] = (assemble(disc, U + dU, U_prev, T_K, dt_s, body)[0]
                    - assemble(disc, U - dU, U_prev, T_K, dt_s, body)[0]) / (2 * h[j])
    return fd


def random_state(disc, rng, scale=0.02):
    return _random_mesh_state(disc.mesh, rng, scale)


def test_tangent_matches_finite_differences(bilayer, rng):
    U = random_state(bilayer, rng)
    U_prev = random_state(bilayer, rng)
    body = np.array([0.0, -981.0])
    K = assemble(bilayer, U, U_prev, 300.0, 600.0, body)[1].toarray()
    fd = finite_difference_tangent(bilayer, U, U_prev, 300.0, 600.0, body)
    err = np.abs(fd - K).max() / np.abs(K).max()
    assert err < 1e-6, err
    assert not np.allclose(K, K.T)  # the coupled tangent is unsymmetric


def test_homogeneous_free_swelling_is_an_equilibrium(bilayer):
    # A single-material block uniformly stretched to the analytic root, mu = 0, steady: zero residual.
    mesh = layered_rectangle(4e-4, [2e-4], nx=2, ny_per_layer=2)
    disc = discretise(mesh, [PNIPAM])
    T = 293.15
    lam = np.sqrt(free_swelling_J(T, PNIPAM))
    U = np.zeros(mesh.n_dof)
    U[: 2 * mesh.n_nodes] = ((lam - 1) * mesh.nodes).ravel()
    R, _ = assemble(disc, U, U, T, np.inf)
    scale = PNIPAM.shear_modulus_Pa * 1e-4  # a stress times a length, per node
    assert np.abs(R).max() < 1e-8 * scale
    U[0] += 1e-6
    assert np.abs(assemble(disc, U, U, T, np.inf)[0]).max() > 1e-3 * scale


def test_storage_term_counts_solvent(bilayer, rng):
    # Sum of R_mu over all vertices with uniform mu: storage only, = total solvent change / dt.
    m = bilayer.mesh
    U = random_state(bilayer, rng)
    U[2 * m.n_nodes:] = 5.0
    U_prev = U.copy()
    U_prev[: 2 * m.n_nodes] = 0.0
    dt = 100.0
    R, _ = assemble(bilayer, U, U_prev, 300.0, dt)
    F = np.eye(2) + np.einsum("eai,eqaJ->eqiJ", U[bilayer.u_dofs].reshape(-1, 9, 2), bilayer.dN2)
    gained = 0.0
    for tag, layer in enumerate(bilayer.layers):
        sel = m.layer == tag
        gained += ((solvent_content(F[sel], layer) - solvent_content(np.eye(2), layer)) * bilayer.dV[sel]).sum()
    assert R[2 * m.n_nodes:].sum() == pytest.approx(gained / dt, rel=1e-10)


@pytest.mark.parametrize("mixing, viscosity", [("pointwise", 0.0), ("projected", 0.0), ("projected", 1e9)])
def test_generalised_plane_strain_tangent_matches_finite_differences(rng, mixing, viscosity):
    mesh = layered_rectangle(4e-4, [1e-4, 1e-4], nx=2, ny_per_layer=1)
    layers = [replace(layer, volume_viscosity_Pa_s=viscosity) for layer in (PNIPAM, PAAM)]
    disc = discretise(mesh, layers, kinematics="generalised_plane_strain", mixing=mixing)
    n = mesh.n_nodes
    assert disc.n_dof == mesh.n_dof + 1 and disc.dofs.stretch == mesh.n_dof
    U = np.zeros(disc.n_dof)
    U[:-1] = _random_mesh_state(mesh, rng)
    U[-1] = 0.04  # out-of-plane stretch 1.04
    U_prev = U + 1e-6 * rng.normal(size=disc.n_dof)
    U_prev[:-1] -= 0.5 * _random_mesh_state(mesh, rng, 0.01)  # a volume change over the step (viscous stress)
    body = np.array([0.0, -981.0])
    dt = 1.0 if viscosity else 600.0
    K = assemble(disc, U, U_prev, 310.0, dt, body)[1].toarray()
    fd = finite_difference_tangent(disc, U, U_prev, 310.0, dt, body)
    if viscosity:  # eta / dt = 1e9 Pa dominates the displacement block
        elastic = discretise(mesh, [PNIPAM, PAAM], kinematics="generalised_plane_strain", mixing=mixing)
        K0 = assemble(elastic, U, U_prev, 310.0, dt, body)[1].toarray()
        assert np.abs(K - K0).max() > 0.5 * np.abs(K).max()
    z = disc.dofs.stretch
    assert np.abs(fd - K).max() / np.abs(K).max() < 1e-6
    # the stretch row and column on their own scale (they couple to every dof)
    assert np.abs(fd[z] - K[z]).max() / np.abs(K[z]).max() < 1e-6
    assert np.abs(fd[:, z] - K[:, z]).max() / np.abs(K[:, z]).max() < 1e-6
    assert np.abs(K[z, :2 * n]).max() > 0 and np.abs(K[2 * n:z, z]).max() > 0


def test_generalised_plane_strain_residual_is_the_net_out_of_plane_force():
    mesh = layered_rectangle(2e-4, [1e-4], nx=1, ny_per_layer=1)
    disc = discretise(mesh, [PNIPAM], kinematics="generalised_plane_strain")
    U = np.zeros(disc.n_dof)
    U[-1] = 0.01
    R, _ = assemble(disc, U, U, 323.0, np.inf, tangent=False)
    # F = diag(1, 1, 1.01), mu = 0, J = lam: P_33 = G (lam - 1/lam) + J Pi(J) / lam, uniform over 2e-8 m^2
    lam = 1.01
    from fea.fem.material import mixing_pressure
    Pi = float(mixing_pressure(np.array(lam), 323.0, PNIPAM)[0])
    expected = (PNIPAM.shear_modulus_Pa * (lam - 1 / lam) + Pi) * 2e-8
    assert R[-1] == pytest.approx(expected, rel=1e-10)
    assert expected > 0  # stretched out of plane at the stress-free state: a tensile force


def test_projected_mixing_filters_sub_element_volume_modes():
    """The projection reproduces Q1 fields and removes exactly the part the Q1 test functions cannot see."""
    from fea.fem.assembly import _project

    mesh = layered_rectangle(1e-4, [1e-4], nx=1, ny_per_layer=1)
    disc = discretise(mesh, [PNIPAM], mixing="projected")
    rng = np.random.default_rng(3)
    bilinear = (rng.normal(size=4) @ disc.N1.T)[None, :]  # a Q1 field at the 9 points
    np.testing.assert_allclose(_project(disc, bilinear), bilinear, rtol=1e-12)
    field = 1.2 + 0.01 * rng.normal(size=(1, 9))
    residual = field - _project(disc, field)
    # orthogonal to every Q1 function under the element's quadrature, and not zero
    np.testing.assert_allclose((residual * disc.dV) @ disc.N1, 0.0, atol=1e-14 * disc.dV.sum())
    assert np.abs(residual).max() > 1e-3
    np.testing.assert_allclose(_project(disc, _project(disc, field)), _project(disc, field), rtol=1e-12)


def test_an_extra_form_kernel_adds_its_terms_through_the_scatter(bilayer, rng):
    """A term is a kernel: here a spring of stiffness k on node 0's x displacement (element 0, local dof 0)."""
    k = 5.0

    def spring(disc, U, U_prev, T_K, dt_s, tangent):
        n_e = disc.elem_dofs.shape[1]
        R_e = np.zeros((len(disc.dV), n_e))
        R_e[0, 0] = k * U[disc.elem_dofs[0, 0]]
        K_e = np.zeros((len(disc.dV), n_e, n_e)) if tangent else None
        if tangent:
            K_e[0, 0, 0] = k
        return R_e, K_e

    U = random_state(bilayer, rng)
    R0, K0 = assemble(bilayer, U, U, 300.0, 600.0)
    R1, K1 = assemble(bilayer, U, U, 300.0, 600.0, kernels=(spring,))
    j = bilayer.elem_dofs[0, 0]
    expected = np.zeros_like(R0)
    expected[j] = k * U[j]
    np.testing.assert_allclose(R1 - R0, expected, atol=1e-12 * np.abs(R0).max())
    diff = (K1 - K0).toarray()
    assert diff[j, j] == pytest.approx(k) and np.count_nonzero(np.abs(diff) > 1e-9 * k) == 1
    R_only, none = assemble(bilayer, U, U, 300.0, 600.0, kernels=(spring,), tangent=False)
    assert none is None and np.allclose(R_only, R1)


@pytest.mark.parametrize("mixing", ["pointwise", "projected"])
def test_volume_viscosity_relaxes_a_block_at_the_kelvin_voigt_rate(mixing):
    # A free block with mu prescribed everywhere (no diffusion) after a step mu: 0 -> -100 J/mol at T_cure.
    # Plane strain, homogeneous: eta dJ/dt = -[Pi(J) - mu/Omega + G (1 - 1/J)], integrated here with the
    # Flory-Huggins pressure written out; backward Euler with dt = tau / 200 must follow it to 1 %.
    R_gas, Omega, T, mu1, eta = 8.314462618, 1.8e-5, 323.0, -100.0, 1e7
    gel = replace(PNIPAM, volume_viscosity_Pa_s=eta)
    chi = float(gel.chi(T))
    phi0 = brentq(lambda p: np.log1p(-p) + p + chi * p * p, 1e-6, 1 - 1e-9, xtol=1e-15)

    def force(J):
        phi = phi0 / J
        return R_gas * T / Omega * (np.log1p(-phi) + phi + chi * phi**2) - mu1 / Omega + gel.shear_modulus_Pa * (1 - 1 / J)

    J_eq = brentq(force, 0.9, 3.0, xtol=1e-14)
    tau = eta * (J_eq - 1.0) / (force(J_eq) - force(1.0))  # secant relaxation time
    mesh = layered_rectangle(1e-4, [1e-4], nx=1, ny_per_layer=1)
    disc = discretise(mesh, [gel], mixing=mixing)
    b = mesh.boundaries
    fixed = np.concatenate([[2 * b["bottom"][0], 2 * b["bottom"][0] + 1, 2 * b["bottom"][-1] + 1],
                            disc.dofs.mu_dof(np.arange(mesh.n_vertices))])
    U = np.zeros(disc.n_dof)
    U[disc.dofs.mu] = mu1
    dt, n = tau / 200, 600
    exact = solve_ivp(lambda t, J: -force(J) / eta, (0, n * dt), [1.0], t_eval=dt * np.arange(1, n + 1),
                      rtol=1e-11, atol=1e-13).y[0]
    J_fe = []
    for _ in range(n):
        U = solve_step(disc, U, U, T, dt, fixed).U
        J_fe.append(float((assemble_J(disc, U) * disc.dV).sum() / disc.dV.sum()))
    J_fe = np.array(J_fe)
    assert abs(J_eq - 1.0) > 0.05  # a real change of volume
    assert np.abs(J_fe - exact).max() < 0.01 * abs(J_eq - 1.0)
    assert abs(J_fe[n // 6] - exact[n // 6]) < 0.01 * abs(exact[n // 6] - J_eq)  # on the way, not only at the end
    # without viscosity the block jumps to equilibrium in the first step
    disc0 = discretise(mesh, [PNIPAM], mixing=mixing)
    U0 = np.zeros(disc0.n_dof)
    U0[disc0.dofs.mu] = mu1
    U0 = solve_step(disc0, U0, U0, T, dt, fixed).U
    assert float(assemble_J(disc0, U0).mean()) == pytest.approx(J_eq, rel=1e-8)


def assemble_J(disc, U):
    """Volume ratio at the quadrature points, (e, q)."""
    return np.linalg.det(deformation_gradient(disc, U)) * disc.dofs.stretch_z(U)
