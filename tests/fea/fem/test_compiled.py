from dataclasses import replace

import numpy as np
import pytest

from fea.fem.assembly import assemble, discretise, gel_kernel
from fea.fem.compiled_gel import gel_kernel_compiled
from fea.fem.material import PAAM, PNIPAM
from fea.fem.mesh import layered_rectangle


def _state(disc, mesh, rng):
    U = np.zeros(disc.n_dof)
    U[: 2 * mesh.n_nodes] = 0.01 * 1e-4 * rng.normal(size=2 * mesh.n_nodes) + 0.03 * mesh.nodes.ravel()
    U[2 * mesh.n_nodes: mesh.n_dof] = rng.normal(scale=100.0, size=mesh.n_vertices)
    if disc.dofs.stretch is not None:
        U[-1] = 0.03
    return U


@pytest.mark.parametrize("kinematics", ["plane_strain", "generalised_plane_strain"])
@pytest.mark.parametrize("mixing", ["pointwise", "projected"])
@pytest.mark.parametrize("viscosity", [0.0, 1e9])
@pytest.mark.parametrize("dt", [1.0, np.inf])
def test_compiled_kernel_matches_the_numpy_kernel(kinematics, mixing, viscosity, dt, rng):
    mesh = layered_rectangle(4e-4, [1e-4, 1e-4], nx=3, ny_per_layer=2)
    layers = [replace(layer, volume_viscosity_Pa_s=viscosity) for layer in (PNIPAM, PAAM)]
    disc = discretise(mesh, layers, kinematics=kinematics, mixing=mixing)
    U = _state(disc, mesh, rng)
    U_prev = U.copy()
    U_prev[: 2 * mesh.n_nodes] -= 0.3 * 0.03 * mesh.nodes.ravel()  # a volume change over the step
    R0, K0 = gel_kernel(disc, U, U_prev, 310.0, dt, True)
    R1, K1 = gel_kernel_compiled(disc, U, U_prev, 310.0, dt, True)
    R2, K2 = gel_kernel_compiled(disc, U, U_prev, 310.0, dt, False)
    assert K2 is None
    assert np.abs(R1 - R0).max() <= 1e-12 * np.abs(R0).max()
    assert np.abs(R2 - R0).max() <= 1e-12 * np.abs(R0).max()
    assert np.abs(K1 - K0).max() <= 1e-12 * np.abs(K0).max()


def test_compiled_kernel_names_an_inadmissible_element():
    mesh = layered_rectangle(2e-4, [1e-4], nx=2, ny_per_layer=1)
    disc = discretise(mesh, [PNIPAM])
    U = np.zeros(disc.n_dof)
    U[: 2 * mesh.n_nodes] = -0.5 * mesh.nodes.ravel()  # J = 0.25, below phi0 = 0.68
    with pytest.raises(ValueError, match=r"pNIPAM: J in element 0 is at or below the polymer fraction phi0 = 0\.68"):
        assemble(disc, U, U, 310.0, np.inf)
