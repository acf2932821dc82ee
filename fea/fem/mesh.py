"""Structured meshes of layered rectangles for Taylor-Hood (Q2 displacement / Q1 potential) elements.

A :class:`Mesh` holds 9-node biquadratic quadrilaterals. Every node carries a
displacement; the corner ("vertex") nodes also carry the chemical potential.
Elements carry integer region tags (``layer`` and ``segment``) and the mesh
names its boundary node sets (``left``, ``right``, ``bottom``, ``top``), so
composite bodies (bilayers, the crawler) can be built from rectangles.

Node numbering of one element (reference coordinates ``xi, eta`` in [-1, 1])::

    3---6---2
    |       |
    7   8   5
    |       |
    0---4---1
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["distorted_square", "Mesh", "layered_rectangle", "block_mesh", "boundary_edges", "boundary_loop_of", "polygon_area"]


@dataclass(frozen=True)
class Mesh:
    """A Q2/Q1 mesh.

    Attributes
    ----------
    nodes : ndarray, shape (n_nodes, 2)
        Reference coordinates, m.
    elements : ndarray of int, shape (n_elements, 9)
        Node indices in the order of the module docstring.
    vertex_of_node : ndarray of int, shape (n_nodes,)
        Index of each node among the potential (vertex) nodes, -1 for mid-side and centre nodes.
    layer, segment : ndarray of int, shape (n_elements,)
        Region tags.
    boundaries : dict of str to ndarray of int
        Named sets of node indices.
    """

    nodes: np.ndarray
    elements: np.ndarray
    vertex_of_node: np.ndarray
    layer: np.ndarray
    segment: np.ndarray
    boundaries: dict = field(default_factory=dict)

    @property
    def n_nodes(self) -> int:
        return len(self.nodes)

    @property
    def n_vertices(self) -> int:
        return int(self.vertex_of_node.max()) + 1

    @property
    def n_dof(self) -> int:
        """Unknowns: two displacements per node and one potential per vertex."""
        return 2 * self.n_nodes + self.n_vertices

    @property
    def vertex_elements(self) -> np.ndarray:
        """Potential-node indices of each element's four corners, shape (n_elements, 4)."""
        return self.vertex_of_node[self.elements[:, :4]]


def _check_positive_int(name: str, value) -> int:
    if isinstance(value, bool) or int(value) != value or value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def layered_rectangle(length_m: float, thicknesses_m, nx: int, ny_per_layer, x0: float = 0.0,
                      y0: float = 0.0, segment: int = 0) -> Mesh:
    """A rectangle of stacked layers, bottom layer first.

    Parameters
    ----------
    length_m : float
        Length along x, m.
    thicknesses_m : sequence of float
        Layer thicknesses from the bottom, m.
    nx : int
        Elements along x.
    ny_per_layer : int or sequence of int
        Elements through each layer's thickness.
    x0, y0 : float
        Lower-left corner, m.
    segment : int
        Segment tag of every element.

    Raises
    ------
    ValueError
        For a non-positive length or thickness, or element counts below 1.
    """
    thick = np.atleast_1d(np.asarray(thicknesses_m, dtype=float))
    if not (np.isfinite(length_m) and length_m > 0):
        raise ValueError(f"length_m must be positive, got {length_m!r}")
    bad = np.flatnonzero(~(np.isfinite(thick) & (thick > 0)))
    if bad.size:
        raise ValueError(f"layer {int(bad[0])} thickness must be positive, got {float(thick[bad[0]])!r} m")
    nx = _check_positive_int("nx", nx)
    ny = np.broadcast_to(np.atleast_1d(ny_per_layer), thick.shape)
    ny = np.array([_check_positive_int(f"ny_per_layer[{i}]", v) for i, v in enumerate(ny)])
    # node grid: (2 nx + 1) columns, 2 sum(ny) + 1 rows
    xs = x0 + np.linspace(0.0, length_m, 2 * nx + 1)
    ys = [np.array([y0])]
    bottom = y0
    for t, n in zip(thick, ny):
        ys.append(bottom + np.linspace(0.0, t, 2 * n + 1)[1:])
        bottom += t
    ys = np.concatenate(ys)
    NX, NY = len(xs), len(ys)
    X, Y = np.meshgrid(xs, ys)  # rows along y
    nodes = np.column_stack([X.ravel(), Y.ravel()])
    grid = np.arange(NX * NY).reshape(NY, NX)
    ex, ey = np.meshgrid(np.arange(nx), np.arange(int(ny.sum())))
    i, j = 2 * ex.ravel(), 2 * ey.ravel()
    elements = np.column_stack([
        grid[j, i], grid[j, i + 2], grid[j + 2, i + 2], grid[j + 2, i],
        grid[j, i + 1], grid[j + 1, i + 2], grid[j + 2, i + 1], grid[j + 1, i], grid[j + 1, i + 1],
    ])
    layer_of_row = np.repeat(np.arange(len(thick)), ny)
    is_vertex = np.zeros((NY, NX), dtype=bool)
    is_vertex[::2, ::2] = True
    vertex_of_node = np.full(NX * NY, -1)
    vertex_of_node[is_vertex.ravel()] = np.arange(int(is_vertex.sum()))
    boundaries = {"left": grid[:, 0], "right": grid[:, -1], "bottom": grid[0, :], "top": grid[-1, :]}
    return Mesh(nodes, elements, vertex_of_node, layer_of_row[ey.ravel()],
                np.full(len(elements), segment), boundaries)


def block_mesh(x_breaks, nx_per_interval, y_breaks, ny_per_interval, layer_of_cell: np.ndarray,
               segment_of_cell: np.ndarray) -> Mesh:
    """A conforming Q2 mesh of the cells of a tensor grid that belong to the body.

    The grid's columns are the intervals between consecutive ``x_breaks``, each
    divided into ``nx_per_interval[i]`` equal elements, and likewise in y.
    A cell ``(j, i)`` (row j along y, column i along x) belongs to the body if
    ``layer_of_cell[j, i] >= 0``; its elements get that layer tag and
    ``segment_of_cell[j, i]``. Nodes no element uses are dropped. Since every
    element is a cell of one tensor grid, neighbours share whole edges: the
    mesh conforms by construction.

    Parameters
    ----------
    x_breaks, y_breaks : sequence of float, increasing, m
    nx_per_interval, ny_per_interval : sequence of int
        Elements per interval (len(breaks) - 1 each).
    layer_of_cell, segment_of_cell : ndarray of int, shape (len(y_breaks) - 1, len(x_breaks) - 1)
        Tags of each grid cell; layer -1 marks a cell outside the body.

    Returns
    -------
    Mesh
        ``boundaries`` holds ``outer``: the outer boundary nodes, counter-clockwise
        (see :func:`boundary_loop_of`), and ``floor``: the nodes at the lowest y.
    """
    xb, yb = np.asarray(x_breaks, dtype=float), np.asarray(y_breaks, dtype=float)
    if np.any(np.diff(xb) <= 0) or np.any(np.diff(yb) <= 0):
        raise ValueError(f"breaks must increase strictly, got x {xb.tolist()} and y {yb.tolist()}")
    nxs = [_check_positive_int(f"nx_per_interval[{i}]", v) for i, v in enumerate(nx_per_interval)]
    nys = [_check_positive_int(f"ny_per_interval[{i}]", v) for i, v in enumerate(ny_per_interval)]
    layer_of_cell = np.asarray(layer_of_cell)
    if layer_of_cell.shape != (len(yb) - 1, len(xb) - 1) or len(nxs) != len(xb) - 1 or len(nys) != len(yb) - 1:
        raise ValueError(f"cell tags of shape {layer_of_cell.shape} and {len(nys)} x {len(nxs)} element counts "
                         f"do not match {len(yb) - 1} x {len(xb) - 1} grid cells")
    xs = np.concatenate([[xb[0]]] + [np.linspace(a, b, 2 * n + 1)[1:] for a, b, n in zip(xb[:-1], xb[1:], nxs)])
    ys = np.concatenate([[yb[0]]] + [np.linspace(a, b, 2 * n + 1)[1:] for a, b, n in zip(yb[:-1], yb[1:], nys)])
    col_of_element = np.repeat(np.arange(len(nxs)), nxs)
    row_of_element = np.repeat(np.arange(len(nys)), nys)
    ey, ex = np.meshgrid(np.arange(len(row_of_element)), np.arange(len(col_of_element)), indexing="ij")
    cell_layer = layer_of_cell[row_of_element[ey], col_of_element[ex]]
    keep = cell_layer.ravel() >= 0
    if not keep.any():
        raise ValueError("no grid cell belongs to the body")
    grid = np.arange(len(xs) * len(ys)).reshape(len(ys), len(xs))
    i, j = 2 * ex.ravel()[keep], 2 * ey.ravel()[keep]
    elements = np.column_stack([
        grid[j, i], grid[j, i + 2], grid[j + 2, i + 2], grid[j + 2, i],
        grid[j, i + 1], grid[j + 1, i + 2], grid[j + 2, i + 1], grid[j + 1, i], grid[j + 1, i + 1],
    ])
    used, new_index = np.unique(elements, return_inverse=True)
    elements = new_index.reshape(elements.shape)
    X, Y = np.meshgrid(xs, ys)
    nodes = np.column_stack([X.ravel(), Y.ravel()])[used]
    is_vertex = np.zeros(len(used), dtype=bool)
    is_vertex[np.unique(elements[:, :4])] = True
    vertex_of_node = np.full(len(used), -1)
    vertex_of_node[is_vertex] = np.arange(int(is_vertex.sum()))
    layer = cell_layer.ravel()[keep]
    segment = np.asarray(segment_of_cell)[row_of_element[ey], col_of_element[ex]].ravel()[keep]
    mesh = Mesh(nodes, elements, vertex_of_node, layer, segment, {})
    outer = boundary_loop_of(mesh)
    floor = np.flatnonzero(np.isclose(nodes[:, 1], yb[0], rtol=0, atol=1e-12 * (yb[-1] - yb[0])))
    return Mesh(nodes, elements, vertex_of_node, layer, segment,
                {"outer": outer, "floor": floor[np.argsort(nodes[floor, 0])]})


#: The four edges of an element as (corner, mid-side, corner) node positions, counter-clockwise.
_EDGES = np.array([[0, 4, 1], [1, 5, 2], [2, 6, 3], [3, 7, 0]])


def boundary_edges(mesh: Mesh, elements: np.ndarray | None = None) -> np.ndarray:
    """Edges of the given elements (default all) that no other of them shares: (n, 3) node indices.

    Each row is (corner, mid-side, corner) in the counter-clockwise sense of its element.
    """
    conn = mesh.elements if elements is None else mesh.elements[np.asarray(elements)]
    edges = conn[:, _EDGES].reshape(-1, 3)
    key = np.sort(edges[:, [0, 2]], axis=1)
    _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    return edges[counts[inverse.ravel()] == 1]


def boundary_loop_of(mesh: Mesh, elements: np.ndarray | None = None) -> np.ndarray:
    """Boundary nodes (mid-side nodes included) of a simply connected set of elements, counter-clockwise.

    Starts at the lowest, then leftmost, corner node.

    Raises
    ------
    ValueError
        If the boundary is not one closed loop (the elements are not simply connected).
    """
    edges = boundary_edges(mesh, elements)
    following = {int(a): (int(m), int(b)) for a, m, b in edges}
    if len(following) != len(edges):
        raise ValueError("the boundary touches itself at a corner; expected one simple loop")
    corners = edges[:, 0]
    start = int(corners[np.lexsort((mesh.nodes[corners, 0], mesh.nodes[corners, 1]))[0]])
    loop, node = [], start
    for _ in range(len(edges)):
        mid, nxt = following[node]
        loop += [node, mid]
        node = nxt
        if node == start:
            break
    if node != start or len(loop) != 2 * len(edges):
        raise ValueError(f"the boundary is not one closed loop ({len(loop) // 2} of {len(edges)} edges reached)")
    return np.array(loop)


def polygon_area(points: np.ndarray) -> float:
    """Signed shoelace area (m^2) of a closed polygon given by its vertices (n, 2), positive counter-clockwise."""
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def distorted_square(L: float, n: int, amplitude: float = 0.08) -> Mesh:
    """An ``n x n`` Q2 mesh of ``[0, L]^2`` with vertices moved by a smooth map that fixes the boundary.

    ``X -> X + a L (sin(pi x) sin(2 pi y), -sin(2 pi x) sin(pi y))`` (``x = X / L``) on the
    vertices; mid-side nodes at the midpoints of the (straight) edges and centre
    nodes at the average of their element's vertices, so every element is a
    bilinear map. The same map at every refinement: element shapes and sizes vary
    by about +-25 % across the mesh.
    """
    base = layered_rectangle(L, [L], nx=n, ny_per_layer=n)
    x, y = base.nodes[:, 0] / L, base.nodes[:, 1] / L
    moved = base.nodes + amplitude * L * np.column_stack([np.sin(np.pi * x) * np.sin(2 * np.pi * y),
                                                          -np.sin(2 * np.pi * x) * np.sin(np.pi * y)])
    nodes = base.nodes.copy()
    el = base.elements
    nodes[el[:, :4]] = moved[el[:, :4]]
    for side, (a, b) in zip(range(4, 8), [(0, 1), (1, 2), (2, 3), (3, 0)]):
        nodes[el[:, side]] = 0.5 * (moved[el[:, a]] + moved[el[:, b]])
    nodes[el[:, 8]] = moved[el[:, :4]].mean(axis=1)
    return Mesh(nodes, el, base.vertex_of_node, base.layer, base.segment, base.boundaries)
