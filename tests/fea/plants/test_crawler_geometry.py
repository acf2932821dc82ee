import numpy as np
import pytest

from fea.core.errors import SettingsError
from fea.fem.mesh import boundary_edges, boundary_loop_of, polygon_area
from fea.plants.crawler_geometry import ACTIVE, PASSIVE, SEGMENTS, CrawlerGeometry, crawler_mesh


def _element_areas(mesh):
    # corner-node quadrilateral areas: exact for the straight-sided, rectangular cells of the grid
    c = mesh.nodes[mesh.elements[:, :4]]
    return np.array([polygon_area(q) for q in c])


@pytest.mark.parametrize("floor_layer", ["passive", "active"])
def test_crawler_mesh_has_the_cured_areas_of_every_region(floor_layer):
    g = CrawlerGeometry(length_A_m=1.2e-3, passive_A_m=1e-4, active_A_m=8e-5, length_B_m=8e-4, passive_B_m=6e-5,
                        active_B_m=1e-4, linker_length_m=4e-4, linker_thickness_m=4e-5, linker_height_m=6e-5,
                        floor_layer=floor_layer)
    mesh = crawler_mesh(g)
    area = _element_areas(mesh)
    expected = {("A", PASSIVE): 1.2e-3 * 1e-4, ("A", ACTIVE): 1.2e-3 * 8e-5, ("linker", PASSIVE): 4e-4 * 4e-5,
                ("B", PASSIVE): 8e-4 * 6e-5, ("B", ACTIVE): 8e-4 * 1e-4}
    for (name, material), value in expected.items():
        sel = (mesh.segment == SEGMENTS.index(name)) & (mesh.layer == material)
        assert area[sel].sum() == pytest.approx(value, rel=1e-12), (name, material)
    assert not np.any((mesh.segment == 1) & (mesh.layer == ACTIVE))
    # the active layer is on top when the passive one faces the floor, and the other way round
    y_active = mesh.nodes[mesh.elements[(mesh.segment == 0) & (mesh.layer == ACTIVE)]][..., 1].mean()
    y_passive = mesh.nodes[mesh.elements[(mesh.segment == 0) & (mesh.layer == PASSIVE)]][..., 1].mean()
    assert (y_active > y_passive) == (floor_layer == "passive")


def test_crawler_mesh_conforms_and_its_contours_close():
    g = CrawlerGeometry()
    mesh = crawler_mesh(g)
    # conforming: every edge is shared by two elements except the outer boundary, whose length is the perimeter
    outer = boundary_edges(mesh)
    length = np.linalg.norm(mesh.nodes[outer[:, 2]] - mesh.nodes[outer[:, 0]], axis=1).sum()
    tA, tB = g.thickness_A_m, g.thickness_B_m
    perimeter = (2 * g.body_length_m + tA + tB + (tA - g.linker_thickness_m) + (tB - g.linker_thickness_m))
    assert length == pytest.approx(perimeter, rel=1e-12)
    assert polygon_area(mesh.nodes[mesh.boundaries["outer"]]) == pytest.approx(_element_areas(mesh).sum(), rel=1e-12)
    for seg, name in enumerate(SEGMENTS):  # each segment's shoelace contour against its element area
        loop = boundary_loop_of(mesh, np.flatnonzero(mesh.segment == seg))
        assert polygon_area(mesh.nodes[loop]) == pytest.approx(_element_areas(mesh)[mesh.segment == seg].sum(),
                                                               rel=1e-12), name
    # suspended linker, floor nodes only under the bilayers, at least the requested elements per layer
    linker_nodes = np.unique(mesh.elements[mesh.segment == 1])
    assert mesh.nodes[linker_nodes, 1].min() == pytest.approx(g.linker_height_m)
    floor_x = mesh.nodes[mesh.boundaries["floor"], 0]
    assert not np.any((floor_x > g.length_B_m + 1e-12) & (floor_x < g.length_B_m + g.linker_length_m - 1e-12))
    column = mesh.nodes[:, 0] == mesh.nodes[mesh.boundaries["floor"][1], 0]
    # below 200 um: B's pNIPAM and part of its pAAm, at least elements_per_layer Q2 elements (2 rows of nodes) each
    below = np.unique(mesh.nodes[column & (mesh.nodes[:, 1] < g.passive_B_m + 1e-12), 1])
    assert len(below) >= 2 * (2 * g.elements_per_layer) + 1


def test_bilayer_b_lies_left_and_a_right():
    g = CrawlerGeometry()
    mesh = crawler_mesh(g)
    span = {name: (mesh.nodes[mesh.elements[mesh.segment == k]][..., 0].min(),
                   mesh.nodes[mesh.elements[mesh.segment == k]][..., 0].max()) for k, name in enumerate(SEGMENTS)}
    assert span["B"] == pytest.approx((0.0, g.length_B_m), abs=1e-15)
    assert span["linker"] == pytest.approx((g.length_B_m, g.length_B_m + g.linker_length_m), abs=1e-15)
    assert span["A"] == pytest.approx((g.length_B_m + g.linker_length_m, g.body_length_m), abs=1e-15)


@pytest.mark.parametrize("change, message", [
    ({"linker_length_m": -1e-4}, r"'linker_length_m' = -0\.0001 must be positive and finite \(bilayer B would overlap"),
    ({"linker_height_m": 0.0}, r"'linker_height_m' = 0\.0: the linker must be suspended above the floor"),
    ({"linker_height_m": 2.6e-4}, r"the linker reaches y = 0\.00031 m .* within both bilayers' end faces"),
    ({"linker_height_m": 1.02e-4}, r"grid lines at y = 0\.0001 and 0\.000102 m .* apart"),
    ({"active_B_m": float("nan")}, r"'active_B_m' = nan must be positive"),
    ({"floor_layer": "middle"}, r"'floor_layer' = 'middle'; expected one of \['passive', 'active'\]"),
])
def test_bad_geometry_is_rejected_with_the_key(change, message):
    with pytest.raises(SettingsError, match=message):
        CrawlerGeometry(**change)


def test_geometry_from_a_config_mapping_checks_keys_and_bounds():
    g = CrawlerGeometry()
    assert CrawlerGeometry.from_mapping({"length_B_m": 6e-4}).body_length_m == pytest.approx(
        g.length_A_m + g.linker_length_m + 6e-4)
    with pytest.raises(SettingsError, match=r"unknown crawler setting\(s\) \['legnth_A_m'\]"):
        CrawlerGeometry.from_mapping({"legnth_A_m": 1e-3})
    with pytest.raises(SettingsError, match=r"crawler setting 'elements_per_layer' = 0 is out of range"):
        CrawlerGeometry.from_mapping({"elements_per_layer": 0})


@pytest.mark.parametrize("per_layer", [1, 2, 4])
def test_every_layer_gets_its_elements_and_thick_layers_are_not_meshed_at_the_thin_ones_spacing(per_layer):
    g = CrawlerGeometry(elements_per_layer=per_layer)
    mesh = crawler_mesh(g)
    corners = mesh.nodes[mesh.elements[:, :4]]
    heights = corners[..., 1].max(1) - corners[..., 1].min(1)
    layers = {("A", PASSIVE): g.passive_A_m, ("A", ACTIVE): g.active_A_m, ("B", PASSIVE): g.passive_B_m,
              ("B", ACTIVE): g.active_B_m, ("linker", PASSIVE): g.linker_thickness_m}
    for (name, material), thickness in layers.items():
        sel = (mesh.segment == SEGMENTS.index(name)) & (mesh.layer == material)
        column = sel & np.isclose(corners[:, 0, 0], corners[sel, 0, 0].min())  # one column of the layer
        assert heights[column].sum() == pytest.approx(thickness, rel=1e-12), (name, material)
        assert column.sum() >= per_layer, (name, material)
        assert heights[column].max() <= thickness / per_layer * (1 + 1e-9), (name, material)
    # the 200 um pAAm layers: elements of at most 100 um at two per layer, not the linker's 25 um
    if per_layer == 2:
        sel = (mesh.segment == SEGMENTS.index("A")) & (mesh.layer == PASSIVE)
        assert heights[sel].max() > 2 * g.linker_thickness_m / per_layer


@pytest.mark.parametrize("end, floor", [(2, 0), (0, 3), (3, 2)])
def test_graded_meshes_keep_the_regions_and_halve_the_elements_at_the_ends_and_the_floor(end, floor):
    uniform = crawler_mesh(CrawlerGeometry())
    g = CrawlerGeometry(end_refinement=end, floor_refinement=floor)
    mesh = crawler_mesh(g)
    area = _element_areas(mesh)
    for seg in range(len(SEGMENTS)):
        for material in (PASSIVE, ACTIVE):
            sel = (mesh.segment == seg) & (mesh.layer == material)
            before = _element_areas(uniform)[(uniform.segment == seg) & (uniform.layer == material)].sum()
            assert area[sel].sum() == pytest.approx(before, rel=1e-12)
    outer = boundary_edges(mesh)
    length = np.linalg.norm(mesh.nodes[outer[:, 2]] - mesh.nodes[outer[:, 0]], axis=1).sum()
    outer0 = boundary_edges(uniform)
    assert length == pytest.approx(np.linalg.norm(uniform.nodes[outer0[:, 2]] - uniform.nodes[outer0[:, 0]],
                                                  axis=1).sum(), rel=1e-12)  # conforming: the same perimeter
    corners = mesh.nodes[mesh.elements[:, :4]]
    width = corners[:, :, 0].max(axis=1) - corners[:, :, 0].min(axis=1)
    height = corners[:, :, 1].max(axis=1) - corners[:, :, 1].min(axis=1)
    left = corners[:, :, 0].min(axis=1)
    for x_end in (0.0, g.length_B_m, g.length_B_m + g.linker_length_m):  # the element right of each end
        next_to = np.isclose(left, x_end, atol=1e-12)
        assert width[next_to].max() == pytest.approx(g.element_length_m * 2.0 ** -end, rel=1e-9)
    bottom = np.isclose(corners[:, :, 1].min(axis=1), 0.0, atol=1e-15)
    # the bottom row: the thinnest floor layer halved, unless the linker's underside (50 um) cuts it lower
    expected = min(min(g.active_A_m, g.active_B_m) * 2.0 ** -floor, g.linker_height_m)
    assert height[bottom].max() == pytest.approx(expected, rel=1e-9)
