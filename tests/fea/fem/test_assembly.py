import numpy as np
import pytest

from fea.fem.assembly import assemble, discretise
from fea.fem.material import PAAM, PNIPAM, free_swelling_J, solvent_content
from fea.fem.mesh import layered_rectangle


@pytest.fixture(scope="module")
def bilayer():
    mesh = layered_rectangle(4e-4, [1e-4, 1e-4], nx=2, ny_per_layer=1)
    return discretise(mesh, [PNIPAM, PAAM])


def random_state(disc, rng, scale=0.02):
    m = disc.mesh
    U = np.zeros(m.n_dof)
    U[: 2 * m.n_nodes] = scale * 1e-4 * rng.normal(size=2 * m.n_nodes) + 0.03 * np.repeat(m.nodes, 1, 0).ravel()
    U[2 * m.n_nodes:] = rng.normal(scale=100.0, size=m.n_vertices)
    return U


def test_tangent_matches_finite_differences(bilayer, rng):
    U = random_state(bilayer, rng)
    U_prev = random_state(bilayer, rng)
    body = np.array([0.0, -981.0])
    R, K = assemble(bilayer, U, U_prev, 300.0, 600.0, body)
    K = K.toarray()
    scale = np.where(np.arange(bilayer.n_dof) < 2 * bilayer.mesh.n_nodes, 1e-10, 1e-4)
    fd = np.empty_like(K)
    for j in range(bilayer.n_dof):
        dU = np.zeros_like(U)
        dU[j] = scale[j]
        fd[:, j] = (assemble(bilayer, U + dU, U_prev, 300.0, 600.0, body)[0]
                    - assemble(bilayer, U - dU, U_prev, 300.0, 600.0, body)[0]) / (2 * scale[j])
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
