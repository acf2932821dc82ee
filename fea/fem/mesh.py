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

__all__ = ["Mesh", "layered_rectangle"]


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
