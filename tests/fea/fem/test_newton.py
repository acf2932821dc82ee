import numpy as np
import pytest

from fea.fem.assembly import discretise
from fea.core.errors import ConvergenceError
from fea.fem.material import PNIPAM, free_swelling_J
from fea.fem.mesh import layered_rectangle
from fea.fem.newton import solve_step


@pytest.fixture(scope="module")
def free_block():
    mesh = layered_rectangle(4e-4, [2e-4], nx=2, ny_per_layer=2)
    n = mesh.n_nodes
    corner, right = mesh.boundaries["left"][0], mesh.boundaries["bottom"][-1]
    # rigid-body modes only, and the bath's mu = 0 at every vertex (steady equilibrium)
    fixed = np.concatenate([[2 * corner, 2 * corner + 1, 2 * right + 1], 2 * n + np.arange(mesh.n_vertices)])
    return discretise(mesh, [PNIPAM]), fixed


@pytest.mark.parametrize("T_C", [20, 30, 41, 45, 50, 60, 65])
def test_free_swelling_matches_the_analytic_root(free_block, T_C):
    disc, fixed = free_block
    T = T_C + 273.15
    U0 = np.zeros(disc.n_dof)
    res = solve_step(disc, U0, U0, T, np.inf, fixed)
    F = np.eye(2) + np.einsum("eai,eqaJ->eqiJ", res.U[disc.u_dofs].reshape(-1, 9, 2), disc.dN2)
    J = np.linalg.det(F)
    assert np.abs(J / free_swelling_J(T, PNIPAM) - 1).max() < 1e-6
    h = np.array(res.history)
    # quadratic convergence: the last decades drop at least twice as fast as the first
    big = h[h > 1e-9]
    assert len(big) >= 3 and np.log(big[-1] / big[-2]) < 1.5 * np.log(big[-2] / big[-3])


def test_failure_names_temperature_step_and_history(free_block):
    disc, fixed = free_block
    U0 = np.zeros(disc.n_dof)
    with pytest.raises(ConvergenceError, match=r"did not converge in 2 iterations at T = 293.15 K, dt = inf s; "
                                               r"residual history \[[0-9.e+, -]+\]"):
        solve_step(disc, U0, U0, 293.15, np.inf, fixed, max_iterations=2)


def test_transient_free_block_in_the_bath_converges():
    # Regression: the natural-monotonicity test alone rejected this first step (residual falling 100x),
    # the residual test alone rejects good steps after diffusion steps; either may accept.
    from fea.plants.hydrogel import HydrogelSettings, build_problem

    problem = build_problem(HydrogelSettings(problem="free_block", nx=8, ny_active=2, kinematics="plane_strain"))
    disc, fixed = problem.disc, problem.fixed
    U = np.zeros(disc.n_dof)
    T = 323.0
    for _ in range(8):
        T -= 0.25
        res = solve_step(disc, U, U, T, 60.0, fixed)
        assert res.iterations <= 8
        U = res.U


@pytest.mark.parametrize("ordering", ["MMD_AT_PLUS_A", "NATURAL"])
def test_every_lu_ordering_reaches_the_analytic_root(free_block, ordering):
    from fea.fem.newton import NewtonCache

    disc, fixed = free_block
    T = 45 + 273.15
    U0 = np.zeros(disc.n_dof)
    res = solve_step(disc, U0, U0, T, np.inf, fixed, cache=NewtonCache(ordering))
    F = np.eye(2) + np.einsum("eai,eqaJ->eqiJ", res.U[disc.u_dofs].reshape(-1, 9, 2), disc.dN2)
    assert np.abs(np.linalg.det(F) / free_swelling_J(T, PNIPAM) - 1).max() < 1e-6


def test_an_unknown_lu_ordering_is_named():
    from fea.fem.newton import NewtonCache

    with pytest.raises(ValueError, match=r"LU ordering 'AMD'; expected one of \['COLAMD', 'MMD_AT_PLUS_A'"):
        NewtonCache("AMD")

