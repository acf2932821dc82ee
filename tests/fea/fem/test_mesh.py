import numpy as np
import pytest

from fea.fem.elements import gauss_2d, geometry, q1_shape, q2_shape
from fea.fem.mesh import layered_rectangle


def test_layered_rectangle_counts_tags_and_boundaries():
    mesh = layered_rectangle(2e-3, [1e-4, 2e-4], nx=4, ny_per_layer=[1, 2])
    assert mesh.elements.shape == (4 * 3, 9)
    assert mesh.n_nodes == (2 * 4 + 1) * (2 * 3 + 1)
    assert mesh.n_vertices == 5 * 4
    assert mesh.n_dof == 2 * mesh.n_nodes + mesh.n_vertices
    np.testing.assert_array_equal(np.bincount(mesh.layer), [4, 8])
    np.testing.assert_allclose(mesh.nodes[mesh.boundaries["top"], 1], 3e-4)
    np.testing.assert_allclose(mesh.nodes[mesh.boundaries["left"], 0], 0.0)
    assert np.all(mesh.vertex_elements >= 0)


def test_shape_functions_partition_unity_and_interpolate():
    pts = np.random.default_rng(0).uniform(-1, 1, size=(20, 2))
    for shape, nn in ((q2_shape, 9), (q1_shape, 4)):
        N, dN = shape(pts)
        assert N.shape == (20, nn)
        np.testing.assert_allclose(N.sum(1), 1.0, atol=1e-14)
        np.testing.assert_allclose(dN.sum(1), 0.0, atol=1e-14)
    # Q2 reproduces x^2 y^2 exactly from its nodal values
    nodes = np.array([(-1, -1), (1, -1), (1, 1), (-1, 1), (0, -1), (1, 0), (0, 1), (-1, 0), (0, 0)], float)
    N, dN = q2_shape(pts)
    f = lambda p: p[:, 0] ** 2 * p[:, 1] ** 2 + p[:, 0] * p[:, 1]
    np.testing.assert_allclose(N @ f(nodes), f(pts), atol=1e-13)
    grad_x = 2 * pts[:, 0] * pts[:, 1] ** 2 + pts[:, 1]
    np.testing.assert_allclose(dN[:, :, 0] @ f(nodes), grad_x, atol=1e-13)


def test_geometry_integrates_area_and_gradients():
    mesh = layered_rectangle(3e-3, [2e-4, 1e-4], nx=3, ny_per_layer=2)
    pts, w = gauss_2d(3)
    N, dN_ref = q2_shape(pts)
    coords = mesh.nodes[mesh.elements]
    dN, dV = geometry(coords, dN_ref, dN_ref, w)
    assert dV.sum() == pytest.approx(3e-3 * 3e-4, rel=1e-12)
    # the gradient of the coordinate field is the identity
    grad = np.einsum("ena,eqnb->eqab", coords, dN)
    np.testing.assert_allclose(grad, np.broadcast_to(np.eye(2), grad.shape), atol=1e-12)
    bad = coords.copy()
    bad[0] = bad[0][[1, 0, 3, 2, 4, 7, 6, 5, 8]]  # mirrored element
    with pytest.raises(ValueError, match="element 0 has a non-positive Jacobian"):
        geometry(bad, dN_ref, dN_ref, w)


@pytest.mark.parametrize("kwargs, message", [
    (dict(length_m=-1.0, thicknesses_m=[1e-4], nx=2, ny_per_layer=1), "length_m must be positive, got -1.0"),
    (dict(length_m=1e-3, thicknesses_m=[1e-4, -2e-4], nx=2, ny_per_layer=1), "layer 1 thickness must be positive"),
    (dict(length_m=1e-3, thicknesses_m=[1e-4], nx=0, ny_per_layer=1), "nx must be a positive integer, got 0"),
    (dict(length_m=1e-3, thicknesses_m=[1e-4], nx=2, ny_per_layer=[0]), r"ny_per_layer\[0\] must be a positive"),
])
def test_bad_geometry_is_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        layered_rectangle(**kwargs)


def test_block_mesh_drops_empty_cells_and_names_its_outer_loop():
    from fea.fem.mesh import block_mesh, boundary_loop_of, polygon_area

    # an L shape: the upper right cell is empty
    layer = np.array([[0, 1], [0, -1]])
    mesh = block_mesh([0.0, 1.0, 3.0], [1, 2], [0.0, 1.0, 2.0], [2, 1], layer, np.zeros((2, 2), int))
    assert len(mesh.elements) == 1 * 2 + 2 * 2 + 1 * 1
    assert mesh.n_nodes == len(np.unique(mesh.elements))  # no orphan nodes
    loop = mesh.boundaries["outer"]
    assert polygon_area(mesh.nodes[loop]) == pytest.approx(1.0 * 2.0 + 2.0 * 1.0)  # counter-clockwise, positive
    assert mesh.nodes[loop[0]].tolist() == [0.0, 0.0]
    assert np.allclose(mesh.nodes[mesh.boundaries["floor"], 1], 0.0) and len(mesh.boundaries["floor"]) == 7
    with pytest.raises(ValueError, match=r"boundary touches itself at a corner"):
        # two cells meeting at one corner only
        diagonal = block_mesh([0.0, 1.0, 2.0], [1, 1], [0.0, 1.0, 2.0], [1, 1], np.array([[0, -1], [-1, 0]]),
                              np.zeros((2, 2), int))
        boundary_loop_of(diagonal)
    with pytest.raises(ValueError, match=r"breaks must increase strictly"):
        block_mesh([0.0, 0.0], [1], [0.0, 1.0], [1], np.zeros((1, 1), int), np.zeros((1, 1), int))
