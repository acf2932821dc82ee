"""Manufactured solutions of the coupled gel problem: observed orders (fewer refinements than the CLI)."""

from dataclasses import replace

import numpy as np
import pytest

from fea.fem.assembly import discretise
from fea.fem.mesh import distorted_square
from fea.verify import mms
from fea.verify.bending import supports_kinematics

COUPLED = {"u_L2": 2.0, "u_H1": 2.0, "mu_L2": 2.0, "mu_H1": 1.0}


def _assert_orders(study):
    for c in study["checks"]:
        assert c["error"] <= mms.ORDER_TOLERANCE, (c["name"], c["orders"])


def test_distorted_mesh_is_valid_and_not_affine():
    mesh = distorted_square(1e-4, 8)
    area = discretise(mesh, [mms.MMS_LAYER]).dV.sum(1)
    assert area.sum() == pytest.approx(1e-8, rel=1e-12)  # the boundary is not moved
    assert area.max() / area.min() > 1.3
    c = mesh.nodes[mesh.elements[:, :4]]
    # opposite edges not parallel: the element maps are bilinear, not affine
    a, b = c[:, 1] - c[:, 0], c[:, 2] - c[:, 3]
    assert np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]).max() > 1e-3 * (1e-4 / 8) ** 2


def test_spatial_orders_of_the_coupled_problem():
    _assert_orders(mms.convergence("coupled", mms.Manufactured(), COUPLED, (4, 8, 16)))


def test_displacement_is_third_order_when_q1_holds_the_potential():
    _assert_orders(mms.convergence("mu in Q1", mms.Manufactured(linear_mu=True), {"u_L2": 3.0, "u_H1": 2.0},
                                   (4, 8, 16)))


def test_backward_euler_is_first_order():
    study = mms.convergence("time", mms.Manufactured(time_dependent=True, linear_mu=True),
                            {"u_L2": 1.0, "mu_L2": 1.0}, steps=(2, 4, 8), n=12)
    _assert_orders(study)


@pytest.mark.skipif(not supports_kinematics(), reason="no generalised plane strain in discretise() yet")
def test_spatial_orders_with_an_out_of_plane_stretch():
    _assert_orders(mms.convergence("gps", mms.Manufactured(stretch_z=1.02), COUPLED, (4, 8, 16)))


def test_a_wrong_source_is_detected():
    # sources computed for a network 0.1 % stiffer than the solver's: the error stops converging
    wrong = replace(mms.MMS_GEL, G=1.001 * mms.MMS_GEL.G)
    study = mms.convergence("wrong", mms.Manufactured(), {"u_L2": 2.0}, (4, 8, 16), gel=wrong)
    assert study["checks"][0]["error"] > mms.ORDER_TOLERANCE
