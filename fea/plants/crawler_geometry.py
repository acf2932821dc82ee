"""Geometry and mesh of the hydrogel crawler: bilayer A, a suspended passive linker, bilayer B (cured state).

The body rests on the floor ``y = 0`` and runs along x: bilayer B on
``[0, L_B]``, the linker on ``[L_B, L_B + L_k]``, bilayer A after it, so a
body that crawls towards A (the larger bilayer, as the defaults do) moves
towards +x, the direction the objective ``F = dx - lambda t`` rewards. Each
bilayer is a passive pAAm layer and an active pNIPAM layer; ``floor_layer``
says which of the two faces the floor (the same for both bilayers). The
linker is passive pAAm, ``linker_thickness_m`` thick, its underside
``linker_height_m`` above the floor, bonded to the end faces of both
bilayers, so it must fit within both of them.

The mesh (:func:`crawler_mesh`) is one tensor grid of Q2 cells restricted to
the body (:func:`fea.fem.mesh.block_mesh`): the y grid lines are the union of
every layer interface and the linker's faces, so all blocks conform. Each
interval is divided into elements of about ``element_length_m`` along x and,
along y, into elements no thicker than ``thickness / elements_per_layer`` of
every layer that the interval crosses (:meth:`CrawlerGeometry.element_height_at`):
each layer gets at least ``elements_per_layer`` elements through it, and the
thick pAAm layers are not meshed at the thin linker's spacing.

Tags: ``mesh.layer`` is the material (:data:`PASSIVE` pAAm, :data:`ACTIVE`
pNIPAM), ``mesh.segment`` the segment (:data:`SEGMENTS`: A, linker, B).

The defaults are the design study's pick (``benchmarks/studies/crawler_design.py``,
docs/crawler.md): the pNIPAM layers face the floor; A is twice as long as B
and its pNIPAM layer is thicker (125 against 100 um, on 200 um of pAAm
each), so the two bilayers swell with a lag and the body crawls towards A (+x).
The mesh (100 um along x, one element through every layer, with the floor
crawler's 5 contact points per edge) is the coarsest whose halving and
doubling of the element length, and two elements per layer, move the
displacement per cycle by under 5 % (-1.5 %, +4.0 %, -2.1 %; 200 um and
coarser put the heating anchor on the wrong bilayer; docs/history.md,
2026-12-17). It costs half the earlier 62.5 um mesh with two per layer.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fea.core.errors import SettingsError
from fea.core.resources import BlockGridSize, block_grid_size
from fea.core.settings import bounded, settings_from_mapping, settings_to_mapping
from fea.fem.mesh import Mesh, block_mesh

__all__ = ["CrawlerGeometry", "crawler_mesh", "crawler_grid", "crawler_mesh_size", "SEGMENTS", "X_ORDER", "PASSIVE", "ACTIVE", "FLOOR_LAYERS"]

SEGMENTS = ("A", "linker", "B")
#: the segments' indices in :data:`SEGMENTS` from left (x = 0) to right: B, the linker, A
X_ORDER = (2, 1, 0)
PASSIVE, ACTIVE = 0, 1
FLOOR_LAYERS = ("passive", "active")


_LENGTH = ": from 10 um (a few layer thicknesses) to 10 cm (a lab-scale body)"
_THICKNESS = ": from 1 um (a thin film) to 1 cm (which swells in H^2 / D_c of about 90 days)"


@dataclass(frozen=True)
class CrawlerGeometry:
    """Cured dimensions (m) and mesh density of the crawler (see the module docstring)."""

    length_A_m: float = bounded(1.6e-3, low=1e-5, high=0.1, doc="bilayer A length, m" + _LENGTH)
    passive_A_m: float = bounded(2e-4, low=1e-6, high=0.01, doc="bilayer A pAAm thickness, m" + _THICKNESS)
    active_A_m: float = bounded(1.25e-4, low=1e-6, high=0.01, doc="bilayer A pNIPAM thickness, m" + _THICKNESS)
    length_B_m: float = bounded(0.8e-3, low=1e-5, high=0.1, doc="bilayer B length, m" + _LENGTH)
    passive_B_m: float = bounded(2e-4, low=1e-6, high=0.01, doc="bilayer B pAAm thickness, m" + _THICKNESS)
    active_B_m: float = bounded(1e-4, low=1e-6, high=0.01, doc="bilayer B pNIPAM thickness, m" + _THICKNESS)
    linker_length_m: float = bounded(5e-4, low=1e-5, high=0.1, doc="linker length, m" + _LENGTH)
    linker_thickness_m: float = bounded(5e-5, low=1e-6, high=0.01, doc="linker thickness, m" + _THICKNESS)
    linker_height_m: float = bounded(5e-5, low=1e-6, high=0.01,
                                     doc="height of the linker's underside above the floor, m (suspended: > 0): "
                                         "from 1 um (clear of the floor's contact smoothing) to 1 cm (the "
                                         "thickness bound of every layer)")
    floor_layer: str = bounded("active", doc="the bilayers' layer that faces the floor", choices=FLOOR_LAYERS)
    element_length_m: float = bounded(1e-4, low=1e-9, high=0.01,
                                      doc="target element length along x, m: from 1 nm (the continuum gel has no "
                                          "meaning below its network mesh of about 10 nm; the resource limits, "
                                          "fea/core/resources.py, reject far coarser meshes already) to 1 cm (one "
                                          "element per segment)")
    elements_per_layer: int = bounded(1, low=1, high=64,
                                      doc="elements (at least) through every layer: from 1 (a Q2 element bends) "
                                          "to 64 (the mesh's size is bounded by the resource limits too)")
    end_refinement: int = bounded(0, low=0, high=6,
                                  doc="graded refinement at the segments' ends: the element next to each end is "
                                      "halved this many times, each next one twice as long, up to the element "
                                      "length; from 0 (uniform) to 6 (1/64 of the element length, below the "
                                      "contact patch of a tipping bilayer)")
    floor_refinement: int = bounded(0, low=0, high=6,
                                    doc="graded refinement at the floor: the bottom row of elements is halved "
                                        "this many times, each next row twice as thick, up to the element height; "
                                        "from 0 (uniform) to 6")

    def __post_init__(self) -> None:
        positive = ("length_A_m", "passive_A_m", "active_A_m", "length_B_m", "passive_B_m", "active_B_m",
                    "linker_length_m", "linker_thickness_m", "element_length_m")
        for key in positive:
            value = getattr(self, key)
            if not (isinstance(value, (int, float)) and np.isfinite(value) and value > 0):
                hint = " (bilayer B would overlap bilayer A)" if key == "linker_length_m" else ""
                raise SettingsError(f"crawler geometry {key!r} = {value!r} must be positive and finite{hint}")
        if not (np.isfinite(self.linker_height_m) and self.linker_height_m > 0):
            raise SettingsError(f"crawler geometry 'linker_height_m' = {self.linker_height_m!r}: the linker must be "
                                f"suspended above the floor (height > 0)")
        if self.floor_layer not in FLOOR_LAYERS:
            raise SettingsError(f"crawler geometry 'floor_layer' = {self.floor_layer!r}; "
                                f"expected one of {list(FLOOR_LAYERS)}")
        top = self.linker_height_m + self.linker_thickness_m
        if top > min(self.thickness_A_m, self.thickness_B_m) * (1 + 1e-12):
            raise SettingsError(
                f"crawler geometry: the linker reaches y = {top!r} m (linker_height_m + linker_thickness_m) but "
                f"must end within both bilayers' end faces (A {self.thickness_A_m!r} m, B {self.thickness_B_m!r} m)")
        breaks = self.y_breaks
        gaps = np.diff(breaks)
        if np.any(gaps < 0.25 * self.element_height_m):
            k = int(np.argmin(gaps))
            raise SettingsError(
                f"crawler geometry: grid lines at y = {float(breaks[k])!r} and {float(breaks[k + 1])!r} m (layer interfaces and the "
                f"linker's faces, from linker_height_m and linker_thickness_m) are {gaps[k]:.3g} m apart, under a "
                f"quarter of the element height {self.element_height_m:.3g} m: move them together or apart")

    @property
    def thickness_A_m(self) -> float:
        return self.passive_A_m + self.active_A_m

    @property
    def thickness_B_m(self) -> float:
        return self.passive_B_m + self.active_B_m

    @property
    def body_length_m(self) -> float:
        """Cured length of the whole body, m."""
        return self.length_A_m + self.linker_length_m + self.length_B_m

    @property
    def element_height_m(self) -> float:
        """Smallest target element height: the thinnest layer over ``elements_per_layer``."""
        return min(self.passive_A_m, self.active_A_m, self.passive_B_m, self.active_B_m,
                   self.linker_thickness_m) / self.elements_per_layer

    def interface_height_m(self, segment: str) -> float:
        """Height of the pAAm/pNIPAM interface of bilayer ``segment`` ("A" or "B")."""
        passive, active = (self.passive_A_m, self.active_A_m) if segment == "A" else (self.passive_B_m, self.active_B_m)
        return passive if self.floor_layer == "passive" else active

    def layer_is_passive(self, segment: str, y: float) -> bool:
        """Whether height ``y`` (m) of bilayer ``segment`` ("A" or "B") lies in its pAAm layer."""
        below = y < self.interface_height_m(segment)
        return below == (self.floor_layer == "passive")

    def layer_thicknesses_at(self, y: float) -> list[float]:
        """Thicknesses (m) of the layers, of any segment, that contain height ``y`` (m)."""
        found = []
        if self.linker_height_m < y < self.linker_height_m + self.linker_thickness_m:
            found.append(self.linker_thickness_m)
        for name, passive, active in (("A", self.passive_A_m, self.active_A_m),
                                      ("B", self.passive_B_m, self.active_B_m)):
            if y < passive + active:
                found.append(passive if self.layer_is_passive(name, y) else active)
        return found

    def element_height_at(self, y: float) -> float:
        """Target element height (m) at height ``y``: the thinnest layer there over ``elements_per_layer``."""
        return min(self.layer_thicknesses_at(y)) / self.elements_per_layer

    @property
    def x_breaks(self) -> np.ndarray:
        """Ends of the segments along x: B, the linker, A (see :data:`X_ORDER`)."""
        return np.cumsum([0.0, self.length_B_m, self.linker_length_m, self.length_A_m])

    @property
    def y_breaks(self) -> np.ndarray:
        lines = {0.0, self.interface_height_m("A"), self.thickness_A_m, self.interface_height_m("B"),
                 self.thickness_B_m, self.linker_height_m, self.linker_height_m + self.linker_thickness_m}
        values = np.array(sorted(lines))
        # lines equal to rounding (e.g. linker top = bilayer top) are one line
        keep = np.concatenate([[True], np.diff(values) > 1e-9 * values[-1]])
        return values[keep]

    @classmethod
    def from_mapping(cls, mapping: dict | None) -> "CrawlerGeometry":
        return settings_from_mapping(cls, mapping, plant="crawler")

    def to_mapping(self) -> dict:
        return settings_to_mapping(self)


def _graded(breaks: np.ndarray, size: float, halvings: int, at: np.ndarray) -> np.ndarray:
    """``breaks`` with graded lines on both sides of each line of ``at`` (inside the span): at ``size / 2^k``
    from it for k = 1 ... ``halvings``, and at ``size`` (no lines for ``halvings`` = 0)."""
    if halvings == 0:
        return breaks
    offsets = size * 2.0 ** -np.arange(0, halvings + 1)
    lines = [breaks] + [a + sign * offsets for a in at for sign in (-1.0, 1.0)]
    values = np.concatenate(lines)
    values = np.unique(values[(values > breaks[0]) & (values < breaks[-1])].tolist() + [breaks[0], breaks[-1]])
    # graded lines within a sliver of a structural line are dropped: the structural line stays
    keep = [v for v in values if v in breaks or np.min(np.abs(breaks - v)) > 0.5 * size * 2.0 ** -halvings]
    merged = np.array(sorted(keep))
    return merged[np.concatenate([[True], np.diff(merged) > 1e-9 * merged[-1]])]


def crawler_grid(geometry: CrawlerGeometry) -> tuple:
    """The crawler's tensor grid of blocks: breaks, elements per block and the blocks' tags.

    Cheap arithmetic on the settings (a few blocks), shared by :func:`crawler_mesh`
    and :func:`crawler_mesh_size`.

    Returns
    -------
    x_breaks, nx, y_breaks, ny, layer, segment
        The breaks (m) and element counts along x and y, and per block
        ``(row j, column i)`` its material (:data:`PASSIVE`, :data:`ACTIVE`, or -1
        outside the body) and its segment index in :data:`SEGMENTS`.
    """
    g = geometry
    xb = _graded(g.x_breaks, g.element_length_m, g.end_refinement, at=g.x_breaks)
    yb = _graded(g.y_breaks, g.element_height_at(0.0), g.floor_refinement, at=np.array([0.0]))
    nx = [max(1, int(round(length / g.element_length_m))) for length in np.diff(xb)]
    ny = [max(1, int(np.ceil(height / g.element_height_at(y) * (1 - 1e-9))))
          for height, y in zip(np.diff(yb), 0.5 * (yb[:-1] + yb[1:]))]
    xc, yc = 0.5 * (xb[:-1] + xb[1:]), 0.5 * (yb[:-1] + yb[1:])
    layer = np.full((len(yc), len(xc)), -1)
    segment = np.full((len(yc), len(xc)), -1)
    for i, x in enumerate(xc):
        seg = X_ORDER[int(np.searchsorted(g.x_breaks, x) - 1)]
        for j, y in enumerate(yc):
            if seg == 1:
                inside = g.linker_height_m < y < g.linker_height_m + g.linker_thickness_m
                material = PASSIVE
            else:
                name = SEGMENTS[seg]
                inside = y < (g.thickness_A_m if name == "A" else g.thickness_B_m)
                material = PASSIVE if g.layer_is_passive(name, y) else ACTIVE
            if inside:
                layer[j, i], segment[j, i] = material, seg
    return xb, nx, yb, ny, layer, segment


def crawler_mesh_size(geometry: CrawlerGeometry) -> BlockGridSize:
    """Element, node and vertex counts of :func:`crawler_mesh`, and its contour nodes, without building it.

    The contours are the record's: each segment's boundary loop and each
    bilayer layer's (seven loops, :func:`fea.plants.crawler.simulate_crawler`).
    """
    _, nx, _, ny, layer, segment = crawler_grid(geometry)
    regions = [segment == k for k in range(len(SEGMENTS))]
    regions += [(segment == k) & (layer == tag) for k in (0, 2) for tag in (PASSIVE, ACTIVE)]
    return block_grid_size(nx, ny, layer >= 0, regions)


def crawler_mesh(geometry: CrawlerGeometry) -> Mesh:
    """The conforming Q2 mesh of the crawler in its cured state (tags: see the module docstring).

    Raises
    ------
    SettingsError
        If a segment or layer ends up without elements.
    """
    xb, nx, yb, ny, layer, segment = crawler_grid(geometry)
    mesh = block_mesh(xb, nx, yb, ny, layer, segment)
    for seg, name in enumerate(SEGMENTS):
        materials = (PASSIVE,) if name == "linker" else (PASSIVE, ACTIVE)
        for material in materials:
            if not np.any((mesh.segment == seg) & (mesh.layer == material)):
                raise SettingsError(f"crawler geometry: segment {name!r} has no "
                                    f"{'passive' if material == PASSIVE else 'active'} elements")
    return mesh
