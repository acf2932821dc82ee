import numpy as np
import pytest

from fea.fem.material import (OMEGA, PAAM, PNIPAM, T_CURE_K, GelLayer, first_piola, free_energy, free_swelling_J,
                     solvent_content, stress_mu_tangent, stress_tangent)


def random_states(rng, n=6):
    F = 1.03 * np.eye(2) + 0.06 * rng.normal(size=(n, 2, 2))  # J well above phi0 = 0.68
    mu = rng.normal(scale=50.0, size=n)
    return F, mu


@pytest.mark.parametrize("layer", [PNIPAM, PAAM])
def test_reference_state_is_stress_free(layer):
    np.testing.assert_allclose(first_piola(np.eye(2), 0.0, T_CURE_K, layer), 0.0, atol=1e-6)
    assert 0 < layer.phi0 < 1


def test_chi_assignment_is_physical():
    assert PNIPAM.chi(293.15) < PNIPAM.chi(338.15)  # cold: better solvent, swollen
    assert PNIPAM.diffusivity(338.15) > 5 * PNIPAM.diffusivity(293.15)
    assert PAAM.chi(293.15) == PAAM.chi(338.15)


def derivative_wrt_F(fn, F, h=1e-7):
    """Central differences of ``fn(F)`` with respect to each F_kL; the kL axes are appended last."""
    columns = []
    for k in range(2):
        for L in range(2):
            dF = np.zeros((2, 2))
            dF[k, L] = h
            columns.append((fn(F + dF) - fn(F - dF)) / (2 * h))
    out = np.stack(columns, axis=-1)
    return out.reshape(out.shape[:-1] + (2, 2))


@pytest.mark.parametrize("layer", [PNIPAM, PAAM])
def test_stress_is_the_gradient_of_the_energy(layer, rng):
    F, mu = random_states(rng)
    T = 305.0
    P = first_piola(F, mu, T, layer)
    fd = derivative_wrt_F(lambda G: free_energy(G, mu, T, layer), F)
    np.testing.assert_allclose(P, fd, rtol=1e-6, atol=1e-6 * np.abs(P).max())
    dpsi_dmu = (free_energy(F, mu + 1e-3, T, layer) - free_energy(F, mu - 1e-3, T, layer)) / 2e-3
    np.testing.assert_allclose(-dpsi_dmu, solvent_content(F, layer), rtol=1e-7)


@pytest.mark.parametrize("layer", [PNIPAM, PAAM])
def test_tangents_match_finite_differences(layer, rng):
    F, mu = random_states(rng)
    T = 330.0
    A = stress_tangent(F, mu, T, layer)
    fd = derivative_wrt_F(lambda G: first_piola(G, mu, T, layer), F)
    np.testing.assert_allclose(A, fd, rtol=1e-6, atol=1e-6 * np.abs(A).max())
    fd_mu = (first_piola(F, mu + 1e-2, T, layer) - first_piola(F, mu - 1e-2, T, layer)) / 2e-2
    np.testing.assert_allclose(stress_mu_tangent(F, layer), fd_mu, rtol=1e-6)


def test_free_swelling_strains_and_equilibrium():
    # docs/design.md, section 5.1: about +8.5 % at 20 C, +4.6 % at 41 C, -1.4 % at 65 C (unconstrained linear strain)
    strain = {TC: free_swelling_J(TC + 273.15, PNIPAM, plane_strain=False) ** (1 / 3) - 1 for TC in (20, 41, 65)}
    assert strain[20] == pytest.approx(0.085, abs=1e-3)
    assert strain[41] == pytest.approx(0.046, abs=1e-3)
    assert strain[65] == pytest.approx(-0.014, abs=1e-3)
    for TC in (20, 30, 41, 45, 50, 60, 65):
        J = free_swelling_J(TC + 273.15, PNIPAM)
        lam = np.sqrt(J)
        P = first_piola(np.diag([lam, lam]), 0.0, TC + 273.15, PNIPAM)
        np.testing.assert_allclose(P, 0.0, atol=1e-9 * PNIPAM.shear_modulus_Pa)
    Js = [free_swelling_J(TC + 273.15, PNIPAM) for TC in (20, 30, 41, 45, 50, 60, 65)]
    assert np.all(np.diff(Js) < 0)  # swollen when cold, collapsed when hot
    assert abs(free_swelling_J(T_CURE_K, PAAM) - 1) < 1e-9 and abs(free_swelling_J(293.15, PAAM) - 1) < 1e-9


def test_bad_states_and_parameters():
    with pytest.raises(ValueError, match=r"J = 0.5 is at or below the polymer fraction phi0 = 0.68"):
        first_piola(np.diag([0.5, 1.0]), 0.0, 300.0, PNIPAM)
    with pytest.raises(ValueError, match="shear_modulus_Pa must be positive and finite, got -1"):
        GelLayer("bad", -1.0, 0.8, 0.9)
    with pytest.raises(ValueError, match="chi must exceed 1/2"):
        GelLayer("bad", 1.0, 0.4, 0.9)
    assert OMEGA == 1.8e-5
