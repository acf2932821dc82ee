"""The finite-element hydrogel plant: verification test problems driven by a temperature schedule.

``python -m fea simulate --plant hydrogel --settings S.yaml --schedule W.json --out R.h5``

Problems (``problem`` in the settings):

``free_block``
    A pNIPAM rectangle in the bath on every face (``mu = 0`` on the whole
    boundary), held only against rigid-body motion. Shape: its area.
``substrate_layer``
    A pNIPAM layer bonded to a rigid, impermeable base, exposed to the bath on
    top, with no lateral strain (an infinitely long layer, the plane-sheet
    problem). Shape: its area.
``bilayer``
    A free strip: passive pAAm below, active pNIPAM on top, in the bath on
    every face, held against rigid-body motion at mid-length. Shape: the area
    of each layer and the curvature of the interface (1/m; negative when the
    ends bend down, which is the physical sense on cooling: the swelling
    active layer ends up on the convex side).

Status: ``free_block`` and ``substrate_layer`` are verified (free swelling,
kinetics, mass conservation, no oscillation; ``python -m fea verify``). The
``bilayer`` runs thanks to the stepper's extrapolation predictor
(:mod:`fea.fem.stepping`); its drained curvature is within 2 % of Timoshenko's
formula from 0.5 K to 20 K of mismatch (``fea.verify.bilayer``).
A Newton failure raises a :class:`ConvergenceError` that names the time, the
step and the residual history, and leaves no record.

Every body starts in the as-cured state (``u = 0``, ``mu = 0``) at
``T_cure = 323 K``. Areas are integrated over the elements (``sum J dV``);
the pose is the body's centroid. ``contours/body`` holds the deformed
boundary, counter-clockwise from the lower-left corner.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fea.fem import material as gel
from fea.fem.assembly import discretise
from fea.core.errors import SettingsError
from fea.fem.mesh import Mesh, layered_rectangle
from fea.core.record import Record
from fea.core.schedule import Schedule
from fea.core.settings import bounded, settings_from_mapping, settings_to_mapping
from fea.fem.stepping import StepControl, integrate

__all__ = ["HydrogelSettings", "PROBLEMS", "simulate_hydrogel", "boundary_loop", "fit_curvature", "minimum_step"]

PROBLEMS = ("free_block", "substrate_layer", "bilayer")


@dataclass(frozen=True)
class HydrogelSettings:
    """Settings of the hydrogel test problems (SI units)."""

    problem: str = bounded("free_block", doc="free_block, substrate_layer or bilayer")
    length_m: float = bounded(2e-3, low=0.0, low_open=True, doc="body length")
    active_thickness_m: float = bounded(1e-4, low=0.0, low_open=True, doc="pNIPAM thickness")
    passive_thickness_m: float = bounded(1e-4, low=0.0, low_open=True, doc="pAAm thickness (bilayer)")
    nx: int = bounded(16, low=1, doc="elements along the length")
    ny_active: int = bounded(2, low=1, doc="elements through the pNIPAM layer")
    ny_passive: int = bounded(2, low=1, doc="elements through the pAAm layer (bilayer)")
    output_dt_s: float = bounded(120.0, low=0.0, low_open=True, doc="output grid spacing")
    min_dt_fraction: float = bounded(0.25, low=0.0, low_open=True,
                                     doc="first and smallest step, in units of h^2 / D_c (h: thinnest element)")
    max_dt_s: float = bounded(600.0, low=0.0, low_open=True, doc="largest time step")
    max_dT_K: float = bounded(0.5, low=0.0, low_open=True, doc="largest bath temperature change per step")
    diffusivity_cold_m2_s: float = bounded(1e-11, low=0.0, low_open=True, doc="solvent diffusivity, cold side")
    diffusivity_hot_m2_s: float = bounded(1e-10, low=0.0, low_open=True, doc="solvent diffusivity, hot side")
    diffusivity_passive_m2_s: float = bounded(gel.PAAM_DIFFUSIVITY_M2_S, low=0.0, low_open=True,
                                              doc="pAAm solvent diffusivity (temperature-independent)")

    def layers(self) -> tuple:
        """(passive, active) gel layers with this run's diffusivities."""
        from dataclasses import replace

        D = {"D_cold_m2_s": self.diffusivity_cold_m2_s, "D_hot_m2_s": self.diffusivity_hot_m2_s}
        D_passive = {"D_cold_m2_s": self.diffusivity_passive_m2_s, "D_hot_m2_s": self.diffusivity_passive_m2_s}
        return replace(gel.PAAM, **D_passive), replace(gel.PNIPAM, **D)

    def __post_init__(self) -> None:
        if self.problem not in PROBLEMS:
            raise SettingsError(f"hydrogel setting 'problem' = {self.problem!r}; expected one of {list(PROBLEMS)}")

    @classmethod
    def from_mapping(cls, mapping: dict | None) -> "HydrogelSettings":
        return settings_from_mapping(cls, mapping, plant="hydrogel")

    def to_mapping(self) -> dict:
        return settings_to_mapping(self)


def boundary_loop(mesh: Mesh) -> np.ndarray:
    """Boundary node indices, counter-clockwise from the lower-left corner (corners once)."""
    b = mesh.boundaries
    return np.concatenate([b["bottom"], b["right"][1:], b["top"][::-1][1:], b["left"][::-1][1:-1]])


def fit_curvature(points: np.ndarray) -> float:
    """Signed mean curvature (1/m) of a polyline (m, 2) ordered along x.

    The slope of the chord direction against the chord arc length, by least
    squares: exact (to the chord/arc factor, a few 1e-5 here) for a circular
    arc, zero for a straight line. Positive when the line turns
    counter-clockwise (the ends bend up).
    """
    seg = np.diff(points, axis=0)
    angle = np.unwrap(np.arctan2(seg[:, 1], seg[:, 0]))
    length = np.hypot(seg[:, 0], seg[:, 1])
    s = np.cumsum(length) - 0.5 * length
    return float(np.polyfit(s, angle, 1)[0])


def minimum_step(settings: HydrogelSettings) -> float:
    """First and smallest time step (s): ``min_dt_fraction * h^2 / D_c``.

    ``h`` is the thinnest element and ``D_c`` pNIPAM's collective diffusivity at
    ``T_cure``. Shorter steps after a sudden change leave a diffusion layer
    thinner than an element and ``mu`` undershoots (no undershoot at 0.2 and
    above, 22 % at 0.02; ``fea.verify.oscillation``). Steps that land on a
    breakpoint or an output time may be shorter.
    """
    h = settings.active_thickness_m / settings.ny_active
    if settings.problem == "bilayer":
        h = min(h, settings.passive_thickness_m / settings.ny_passive)
    return settings.min_dt_fraction * h**2 / gel.collective_diffusivity(gel.T_CURE_K, settings.layers()[1])


def _setup(s: HydrogelSettings):
    if s.problem == "bilayer":
        mesh = layered_rectangle(s.length_m, [s.passive_thickness_m, s.active_thickness_m], s.nx,
                                 [s.ny_passive, s.ny_active])
        layers = list(s.layers())
    else:
        mesh = layered_rectangle(s.length_m, [s.active_thickness_m], s.nx, [s.ny_active])
        layers = [s.layers()[1]]
    n, b = mesh.n_nodes, mesh.boundaries
    vertex = mesh.vertex_of_node
    loop = boundary_loop(mesh)
    if s.problem == "substrate_layer":
        top_v = vertex[b["top"]]
        fixed = [2 * np.arange(n), 2 * b["bottom"] + 1, 2 * n + top_v[top_v >= 0]]
    else:
        bath_v = vertex[loop]
        fixed = [2 * n + bath_v[bath_v >= 0]]
        if s.problem == "free_block":
            fixed.append(np.array([2 * b["bottom"][0], 2 * b["bottom"][0] + 1, 2 * b["bottom"][-1] + 1]))
        else:
            mid_bottom, mid_top = b["bottom"][s.nx], b["top"][s.nx]
            fixed.append(np.array([2 * mid_bottom, 2 * mid_bottom + 1, 2 * mid_top]))
    return mesh, layers, np.unique(np.concatenate(fixed)), loop


def simulate_hydrogel(schedule: Schedule, settings: HydrogelSettings) -> Record:
    """Run one test problem over the schedule and return its record (see module docstring)."""
    mesh, layers, fixed, loop = _setup(settings)
    disc = discretise(mesh, layers)
    n = mesh.n_nodes
    min_dt = minimum_step(settings)
    interface = np.flatnonzero(np.isclose(mesh.nodes[:, 1], settings.passive_thickness_m))

    def observe(U: np.ndarray, T_K: float) -> tuple:
        x = mesh.nodes + U[: 2 * n].reshape(n, 2)
        F = np.eye(2) + np.einsum("eai,eqaJ->eqiJ", U[disc.u_dofs].reshape(-1, 9, 2), disc.dN2)
        J = F[..., 0, 0] * F[..., 1, 1] - F[..., 0, 1] * F[..., 1, 0]
        dA = J * disc.dV
        areas = [float(dA[mesh.layer == k].sum()) for k in range(len(layers))]
        centroid = np.einsum("eq,eqi->i", dA, np.einsum("qa,eai->eqi", disc.N2, x[mesh.elements])) / dA.sum()
        if settings.problem == "bilayer":
            shape = [areas[1], areas[0], fit_curvature(x[interface])]
        else:
            shape = [sum(areas)]
        return np.array(shape), np.array([centroid[0], centroid[1], 0.0]), x[loop]

    control = StepControl(min_dt, min_dt, max(settings.max_dt_s, min_dt), settings.max_dT_K)
    grid = schedule.output_grid(settings.output_dt_s)
    obs, stats = integrate(disc, schedule, np.zeros(mesh.n_dof), fixed, grid, observe, control)
    names = (("area_active_m2", "area_passive_m2", "curvature_1_per_m") if settings.problem == "bilayer"
             else ("area_m2",))
    stats.update({"dof": int(mesh.n_dof), "elements": int(len(mesh.elements))})
    return Record(
        plant="hydrogel",
        time_s=grid,
        temperature_C=schedule.temperature_at(grid),
        shape=np.stack([o[0] for o in obs]),
        shape_names=names,
        shape_units="m^2 (areas), 1/m (curvature)",
        pose=np.stack([o[1] for o in obs]),
        pose_units="m, m, rad",
        body_length_m=settings.length_m,
        schedule=schedule,
        settings=settings.to_mapping(),
        solver_stats=stats,
        contours={"body": np.stack([o[2] for o in obs])},
    )
