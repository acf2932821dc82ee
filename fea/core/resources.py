"""Resource estimates of a finite-element simulation from its settings alone, and the limits they must meet.

Every finite-element plant meshes its body as a tensor grid of blocks (the
hydrogel's layers, the crawler's segments and layers), each divided into Q2
elements. :func:`block_grid_size` counts the elements, nodes and potential
vertices of such a grid, and the nodes of the contours a record stores at
every output, by arithmetic on the per-block element counts: no mesh is built,
so even a mesh of billions of elements is counted in microseconds.

:func:`fe_peak_memory_gib` turns the counts into the peak resident memory of
one ``python -m fea simulate`` process. The model is linear in four terms:

``base``
    the process with numpy, scipy, numba and h5py loaded and the compiled
    kernels in memory;
``per element``
    the assembly's per-quadrature-point arrays (nine points of a 23 x 23
    element matrix and its derivatives);
``per DOF and node line across``
    the LU factors: on a strip-like mesh the fill of a fill-reducing order is
    at most that of a band as wide as the number of node lines across the
    strip (its narrower direction), so this term bounds it;
``per contour node and output``
    the contours of the record (two coordinates per node and output, held as
    the list of observations, stacked, and written).

The coefficients are fitted to peak resident memory measured on the crawler
and the hydrogel bilayer, then raised so that the model lies above every
measurement (``python -m benchmarks.perf.memory_model``; docs/fea.md, "Memory").

:class:`ResourceLimits` holds the two limits (the workflow's ``limits:``
config section, ``python -m fea simulate --max-dofs/--max-memory-gib``); they
are not plant settings, so they never enter a cache key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from fea.core.errors import SettingsError

__all__ = ["BlockGridSize", "block_grid_size", "ResourceEstimate", "ResourceLimits", "fe_peak_memory_gib",
           "MEMORY_MODEL", "DEFAULT_MAX_DOFS", "DEFAULT_MAX_MEMORY_GIB", "MAX_DOFS_RANGE", "MAX_MEMORY_GIB_RANGE",
           "check_estimate", "fe_memory_terms", "fe_estimate", "limits_schema"]

GIB = 1024.0 ** 3


@dataclass(frozen=True)
class BlockGridSize:
    """Counts of a Q2 mesh on a tensor grid of blocks (see :func:`block_grid_size`).

    Attributes
    ----------
    elements : int
        Q2 elements.
    nodes : int
        Nodes (corners, mid-sides and centres of the elements), each carrying two displacements.
    vertices : int
        Element corners, each carrying the chemical potential.
    lines_across : int
        Node lines across the mesh's narrower direction: the lesser of the
        number of distinct node x positions and node y positions.
    contour_nodes : int
        Nodes of all the boundary loops the record stores (one per region).
    """

    elements: int
    nodes: int
    vertices: int
    lines_across: int
    contour_nodes: int

    def dofs(self, stretch: bool) -> int:
        """Unknowns: two displacements per node, a potential per vertex, and the out-of-plane stretch if any."""
        return 2 * self.nodes + self.vertices + int(stretch)


def _line_groups(counts: Sequence[int], order: int) -> list[tuple[int, tuple[int, ...]]]:
    """Node lines of one axis, grouped: ``(how many lines, the intervals they touch)``.

    ``order`` is 2 for all the Q2 nodes and 1 for the vertices. A break between
    two intervals is one line touching both; the inside of interval ``i`` holds
    ``order * counts[i] - 1`` lines touching ``i`` alone.
    """
    groups: list[tuple[int, tuple[int, ...]]] = [(1, (0,))]
    last = len(counts) - 1
    for i, n in enumerate(counts):
        if order * n - 1 > 0:
            groups.append((order * n - 1, (i,)))
        groups.append((1, (i, i + 1) if i < last else (i,)))
    return groups


def _perimeter_nodes(nx: Sequence[int], ny: Sequence[int], region: np.ndarray) -> int:
    """Nodes on the boundary of the blocks ``region`` (bool, shape (len(ny), len(nx))): two per element edge."""
    total = 0
    rows, cols = region.shape
    for j, i in np.argwhere(region).tolist():
        open_sides_x = int(i == 0 or not region[j, i - 1]) + int(i == cols - 1 or not region[j, i + 1])
        open_sides_y = int(j == 0 or not region[j - 1, i]) + int(j == rows - 1 or not region[j + 1, i])
        total += 2 * ny[j] * open_sides_x + 2 * nx[i] * open_sides_y
    return int(total)


def block_grid_size(nx: Sequence[int], ny: Sequence[int], active: np.ndarray,
                    regions: Sequence[np.ndarray] = ()) -> BlockGridSize:
    """Counts of the Q2 mesh of the active blocks of a tensor grid, without building it.

    Parameters
    ----------
    nx, ny : sequence of int
        Elements along x in each column of blocks and along y in each row (each >= 1).
    active : ndarray of bool, shape (len(ny), len(nx))
        The blocks that belong to the body (``active[j, i]``: row ``j``, column ``i``).
    regions : sequence of ndarray of bool, same shape
        The regions whose boundary loops the record stores at every output.

    Returns
    -------
    BlockGridSize
        Exact node and vertex counts of the conforming mesh of the active
        blocks (nodes no active element uses are not counted, as
        :func:`fea.fem.mesh.block_mesh` drops them); the contour nodes are
        exact for simply connected regions.
    """
    nx, ny = [int(v) for v in nx], [int(v) for v in ny]
    active = np.asarray(active, dtype=bool)
    if active.shape != (len(ny), len(nx)):
        raise ValueError(f"active has shape {active.shape}; expected ({len(ny)}, {len(nx)}) for the blocks")
    elements = sum(nx[i] * ny[j] for j, i in zip(*np.nonzero(active)))
    counts = []
    for order in (2, 1):
        gx, gy = _line_groups(nx, order), _line_groups(ny, order)
        counts.append(sum(cx * cy for cx, ax in gx for cy, ay in gy if active[np.ix_(ay, ax)].any()))
    used_columns, used_rows = active.any(axis=0), active.any(axis=1)
    lines_x = 2 * sum(n for n, used in zip(nx, used_columns) if used) + 1
    lines_y = 2 * sum(n for n, used in zip(ny, used_rows) if used) + 1
    contour = sum(_perimeter_nodes(nx, ny, np.asarray(r, dtype=bool) & active) for r in regions)
    return BlockGridSize(int(elements), int(counts[0]), int(counts[1]), int(min(lines_x, lines_y)), int(contour))


MEMORY_MODEL = {
    "base_gib": 0.24,
    "gib_per_element": 9.5e-5,
    "gib_per_dof_line": 7.2e-8,
    "gib_per_contour_point": 5.2e-8,
}
"""Coefficients of :func:`fe_peak_memory_gib`, GiB: the least-squares fit to 17 measured peaks
(``python -m benchmarks.perf.memory_model``: base 0.192, 7.58e-5 per element, 5.74e-8 per DOF and line across,
4.14e-8 per contour node and output, within -12 % and +10 % of every peak) times 1.25, so that the model lies
above every measurement by at least 9 % (docs/fea.md, "Memory")."""

DEFAULT_MAX_DOFS = 25_000
"""Default limit on a finite-element mesh's unknowns (the ``limits.max_dofs`` config key)."""
DEFAULT_MAX_MEMORY_GIB = 1.5
"""Default limit on the estimated peak memory of one simulation, GiB (``limits.max_memory_gib``)."""
MAX_DOFS_RANGE = (100, 10_000_000)
"""Allowed ``max_dofs``: from a few elements (one Q2 element has 23 unknowns) to 10^7 (about 100 GiB on the model)."""
MAX_MEMORY_GIB_RANGE = (0.25, 256.0)
"""Allowed ``max_memory_gib``: from the base process (about 0.2 GiB) to 256 GiB (the largest common hosts)."""


def fe_memory_terms(elements: int, dofs: int, lines_across: int, output_points: int,
                    contour_nodes: int) -> tuple[float, float, float, float]:
    """The four terms of the memory model: 1, elements, DOFs x node lines across, contour nodes x outputs."""
    return 1.0, float(elements), float(dofs) * float(lines_across), float(output_points) * float(contour_nodes)


def fe_peak_memory_gib(elements: int, dofs: int, lines_across: int, output_points: int,
                       contour_nodes: int, model: Mapping[str, float] = MEMORY_MODEL) -> float:
    """Estimated peak resident memory (GiB) of one finite-element simulation process.

    Parameters
    ----------
    elements, dofs, lines_across, contour_nodes : int
        The mesh's counts (:class:`BlockGridSize`, :meth:`BlockGridSize.dofs`).
    output_points : int
        Outputs of the record (the schedule's duration over ``output_dt_s``, plus 2).
    model : mapping, optional
        The coefficients (default :data:`MEMORY_MODEL`).

    Returns
    -------
    float
        ``base + c_e elements + c_l dofs lines_across + c_c output_points contour_nodes``, GiB.
    """
    coefficients = (model["base_gib"], model["gib_per_element"], model["gib_per_dof_line"],
                    model["gib_per_contour_point"])
    terms = fe_memory_terms(elements, dofs, lines_across, output_points, contour_nodes)
    return float(sum(c * t for c, t in zip(coefficients, terms)))


@dataclass(frozen=True)
class ResourceEstimate:
    """What one simulation would need, estimated from its settings (and its number of outputs).

    Attributes
    ----------
    plant : str
    dofs : int
        Unknowns of the finite-element mesh (0 for a plant without a mesh).
    memory_gib : float
        Estimated peak resident memory of the simulation process, GiB.
    keys : str
        The settings that set the size, with their values, for messages (e.g. ``"'nx' = 4096, 'ny_active' = 4"``).
    mesh : BlockGridSize or None
        The mesh's counts (None for a plant without a mesh).
    """

    plant: str
    dofs: int
    memory_gib: float
    keys: str
    mesh: BlockGridSize | None = None

    def within(self, limits: "ResourceLimits") -> bool:
        """Whether both the DOF count and the memory are at or under ``limits``."""
        return self.dofs <= limits.max_dofs and self.memory_gib <= limits.max_memory_gib


@dataclass(frozen=True)
class ResourceLimits:
    """Limits on one simulation, checked on its :class:`ResourceEstimate` before it starts.

    Parameters
    ----------
    max_dofs : int
        Most unknowns of a finite-element mesh, in :data:`MAX_DOFS_RANGE`.
    max_memory_gib : float
        Most estimated peak memory of one simulation process, GiB, in :data:`MAX_MEMORY_GIB_RANGE`.

    Raises
    ------
    SettingsError
        For a value of the wrong type or outside its range, naming the key.
    """

    max_dofs: int = DEFAULT_MAX_DOFS
    max_memory_gib: float = DEFAULT_MAX_MEMORY_GIB
    names: tuple[str, str] = field(default=("limits.max_dofs", "limits.max_memory_gib"), compare=False)

    def __post_init__(self) -> None:
        dofs_name, memory_name = self.names
        low, high = MAX_DOFS_RANGE
        if isinstance(self.max_dofs, bool) or not isinstance(self.max_dofs, (int, np.integer)) \
                or not low <= self.max_dofs <= high:
            raise SettingsError(f"{dofs_name} = {self.max_dofs!r}; expected an integer in [{low}, {high}]")
        low_gib, high_gib = MAX_MEMORY_GIB_RANGE
        value = self.max_memory_gib
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
                or not (math.isfinite(value) and low_gib <= value <= high_gib):
            raise SettingsError(f"{memory_name} = {value!r}; expected a number of GiB in [{low_gib:g}, {high_gib:g}]")

    @classmethod
    def from_mapping(cls, mapping: Mapping | None, names: tuple[str, str] | None = None) -> "ResourceLimits":
        """Limits from a mapping with the keys ``max_dofs`` and ``max_memory_gib`` (missing: the defaults)."""
        mapping = dict(mapping or {})
        unknown = sorted(set(mapping) - {"max_dofs", "max_memory_gib"})
        if unknown:
            raise SettingsError(f"unknown limit(s) {unknown}; known limits are ['max_dofs', 'max_memory_gib']")
        return cls(**mapping, **({} if names is None else {"names": names}))


def check_estimate(estimate: ResourceEstimate | None, limits: ResourceLimits) -> None:
    """Raise a :class:`SettingsError` naming the settings, the estimate and the limit if ``estimate`` exceeds it.

    ``None`` (a plant without an estimate) passes.
    """
    if estimate is None or estimate.within(limits):
        return
    dofs_name, memory_name = limits.names
    over = []
    if estimate.dofs > limits.max_dofs:
        over.append(f"{dofs_name} = {limits.max_dofs:,}")
    if estimate.memory_gib > limits.max_memory_gib:
        over.append(f"{memory_name} = {limits.max_memory_gib:g} GiB")
    raise SettingsError(
        f"{estimate.plant} settings {estimate.keys} give an estimated {estimate.dofs:,} DOF and "
        f"{estimate.memory_gib:.3g} GiB of peak memory per simulation (fea/core/resources.py), over "
        f"{' and '.join(over)}; coarsen the mesh, or raise {' and '.join(n for n in limits.names)}"
    )


def record_keys(output_dt_s: float, output_points: int, record_gib: float, memory_gib: float) -> str:
    """``", 'output_dt_s' = 1 s (20,002 outputs)"`` when the record takes over a quarter of the memory, else ``""``."""
    if record_gib <= 0.25 * memory_gib:
        return ""
    return f", 'output_dt_s' = {output_dt_s!r} s ({output_points:,} outputs)"


def fe_estimate(plant: str, size: BlockGridSize, stretch: bool, output_points: int, output_dt_s: float,
                keys: str) -> ResourceEstimate:
    """The :class:`ResourceEstimate` of a finite-element simulation on a mesh of ``size``.

    Parameters
    ----------
    plant : str
    size : BlockGridSize
        The mesh's counts.
    stretch : bool
        Whether the kinematics has the out-of-plane stretch unknown (generalised plane strain).
    output_points : int
        Outputs of the record.
    output_dt_s : float
        The output spacing, s (named in the message when the record dominates).
    keys : str
        The mesh settings with their values, for messages.
    """
    dofs = size.dofs(stretch)
    memory = fe_peak_memory_gib(size.elements, dofs, size.lines_across, output_points, size.contour_nodes)
    record = MEMORY_MODEL["gib_per_contour_point"] * output_points * size.contour_nodes
    return ResourceEstimate(plant, dofs, memory, keys + record_keys(output_dt_s, output_points, record, memory), size)


def limits_schema() -> dict:
    """JSON Schema of the workflow config's ``limits:`` section (added by :func:`analysis.pipeline.config.load_schema`)."""
    return {
        "description": (
            "Resource limits of every simulation, checked on an estimate from the settings alone before any job "
            "(fea/core/resources.py; docs/fea.md, 'Memory'): a finite-element plant's mesh unknowns and the "
            "estimated peak memory of one simulation process (mesh, LU factors, the record). Passed to every "
            "simulation job (python -m fea simulate --max-dofs, --max-memory-gib), so a config that raises them "
            "runs its jobs; not part of any cache key."),
        "type": "object",
        "additionalProperties": False,
        "default": {},
        "properties": {
            "max_dofs": {
                "description": (
                    f"Most unknowns of a finite-element mesh, in [{MAX_DOFS_RANGE[0]}, {MAX_DOFS_RANGE[1]}]: "
                    f"one Q2 element has 23, and 10^7 would need about 100 GiB. The default {DEFAULT_MAX_DOFS} is "
                    "20 times the default crawler's 1,242: at 24,000 a Newton iteration took 0.19 s against "
                    "0.013 s (docs/fea.md, 'Memory'), so a crawler cycle of about 2,200 of them takes 7 min."),
                "type": "integer", "minimum": MAX_DOFS_RANGE[0], "maximum": MAX_DOFS_RANGE[1],
                "default": DEFAULT_MAX_DOFS},
            "max_memory_gib": {
                "description": (
                    f"Most estimated peak memory of one simulation process, GiB, in [{MAX_MEMORY_GIB_RANGE[0]:g}, "
                    f"{MAX_MEMORY_GIB_RANGE[1]:g}]: the process with its libraries takes about 0.2 GiB, and 256 "
                    f"GiB is the largest common host. The default {DEFAULT_MAX_MEMORY_GIB:g} keeps every accepted "
                    "simulation under 2 GiB (the model lies at least 9 % above every measured peak). Finite-element "
                    "plants; the swimmer's memory is bounded by its MAX_POSE_STEPS (0.71 GiB at the bound)."),
                "type": "number", "minimum": MAX_MEMORY_GIB_RANGE[0], "maximum": MAX_MEMORY_GIB_RANGE[1],
                "default": DEFAULT_MAX_MEMORY_GIB},
        },
    }
