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
    every face, held on its mid-length symmetry plane (``u_x = 0`` there, and
    ``u_y = 0`` at its bottom node). Shape: the area
    of each layer and the curvature of the interface (1/m; negative when the
    ends bend down, which is the physical sense on cooling: the swelling
    active layer ends up on the convex side).

Status: all three are verified (free swelling, kinetics, mass conservation,
no oscillation, drained bilayer curvature against the laminate formula;
``python -m fea verify``), and the bilayer runs every cycle of the waveform
box, the steepest ramps included, thanks to the projected mixing energy and
the volume viscosity (docs/fea.md, "Fast heating"). A Newton failure at the
minimum step raises a :class:`ConvergenceError` that names the time, the
step, the residual history and how close the state was to the spinodal, and
leaves no record.

Every body starts in drained equilibrium with the bath at the schedule's first
temperature (:func:`initial_state`), reached from the as-cured state at
``T_cure = 323 K``. Areas are integrated over the elements (``sum J dV``);
the pose is the body's centroid. ``contours/body`` holds the deformed
boundary, counter-clockwise from the lower-left corner.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace

import numpy as np

from fea.core.errors import ConvergenceError, SettingsError
from fea.core.record import Record
from fea.core.resources import (
    BlockGridSize,
    ResourceEstimate,
    block_grid_size,
    fe_estimate,
)
from fea.core.schedule import Schedule
from fea.core.settings import bounded, settings_from_mapping, settings_to_mapping
from fea.fem import material as gel
from fea.fem.assembly import (
    Discretisation,
    deformation_gradient,
    discretise,
    inverse_2x2,
)
from fea.fem.mesh import Mesh, layered_rectangle
from fea.fem.newton import solve_step
from fea.fem.stepping import C_TO_K, StepControl, integrate
from fea.plants.gel_settings import GelSolverSettings

__all__ = ["GelSolverSettings", "HydrogelSettings", "integrate_reporting_spinodal", "PROBLEMS", "simulate_hydrogel", "hydrogel_mesh_size", "hydrogel_resources", "boundary_loop", "fit_curvature", "minimum_step"]

PROBLEMS = ("free_block", "substrate_layer", "bilayer")
log = logging.getLogger(__name__)


@dataclass(frozen=True)
class HydrogelSettings(GelSolverSettings):
    """Settings of the hydrogel test problems (SI units)."""

    problem: str = bounded("free_block", doc="the test problem", choices=PROBLEMS)
    length_m: float = bounded(2e-3, low=1e-5, high=0.1,
                              doc="body length, m: from 10 um (a few layer thicknesses) to 10 cm (a lab-scale strip)")
    active_thickness_m: float = bounded(1e-4, low=1e-6, high=0.01,
                                        doc="pNIPAM thickness, m: from 1 um (a thin film) to 1 cm (which swells in "
                                            "H^2 / D_c of about 90 days)")
    passive_thickness_m: float = bounded(1e-4, low=1e-6, high=0.01,
                                         doc="pAAm thickness (bilayer), m: from 1 um (a thin film) to 1 cm")
    nx: int = bounded(16, low=1, high=4096, doc="elements along the length (the mesh's size is bounded by the "
                                                "resource limits too, fea/core/resources.py)")
    ny_active: int = bounded(4, low=1, high=1024, doc="elements through the pNIPAM layer (the mesh's size is "
                                                      "bounded by the resource limits too)")
    ny_passive: int = bounded(4, low=1, high=1024, doc="elements through the pAAm layer (bilayer; the mesh's size "
                                                       "is bounded by the resource limits too)")

    def __post_init__(self) -> None:
        if self.problem not in PROBLEMS:
            raise SettingsError(f"hydrogel setting 'problem' = {self.problem!r}; expected one of {list(PROBLEMS)}")
        self.check_solver_settings("hydrogel")

    @classmethod
    def from_mapping(cls, mapping: dict | None) -> "HydrogelSettings":
        return settings_from_mapping(cls, mapping, plant="hydrogel")

    def to_mapping(self) -> dict:
        return settings_to_mapping(self)


def hydrogel_mesh_size(settings: HydrogelSettings) -> BlockGridSize:
    """Element, node and vertex counts of the problem's mesh, and its contour nodes, without building it.

    The mesh is ``nx`` elements along the length over one layer (``ny_active``)
    or, for the bilayer, two (``ny_passive`` below ``ny_active``); the record
    stores its boundary loop.
    """
    ny = [settings.ny_passive, settings.ny_active] if settings.problem == "bilayer" else [settings.ny_active]
    everything = np.ones((len(ny), 1), dtype=bool)
    return block_grid_size([settings.nx], ny, everything, [everything])


def hydrogel_resources(settings: HydrogelSettings, output_points: int) -> ResourceEstimate:
    """Estimated DOFs and peak memory of a hydrogel simulation with ``output_points`` outputs, from the settings alone.

    Counts the mesh (:func:`hydrogel_mesh_size`, no mesh built) and applies
    :func:`fea.core.resources.fe_peak_memory_gib`.
    """
    size = hydrogel_mesh_size(settings)
    stretch = settings.problem != "substrate_layer" and settings.kinematics == "generalised_plane_strain"
    keys = f"'nx' = {settings.nx}, 'ny_active' = {settings.ny_active}"
    if settings.problem == "bilayer":
        keys += f", 'ny_passive' = {settings.ny_passive}"
    keys += f" (problem {settings.problem!r})"
    return fe_estimate("hydrogel", size, stretch, output_points, settings.output_dt_s, keys)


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
    return settings.min_dt_fraction * h**2 / max(gel.collective_diffusivity(gel.T_CURE_K, layer)
                                                 for layer in settings.layers())


@dataclass(frozen=True)
class Problem:
    """A discretised test problem: mesh, materials, prescribed dofs and the nodes that are observed.

    Attributes
    ----------
    mesh : Mesh
    disc : Discretisation
    fixed : ndarray of int
        Prescribed dofs (rigid-body supports, bath potentials, a fixed stretch).
    boundary : ndarray of int
        Boundary nodes, counter-clockwise from the lower-left corner.
    interface : ndarray of int
        Nodes on the pAAm/pNIPAM interface (bilayer), ordered along x; else empty.
    """

    mesh: Mesh
    disc: Discretisation
    fixed: np.ndarray
    boundary: np.ndarray
    interface: np.ndarray


def build_problem(s: HydrogelSettings) -> Problem:
    """Mesh, materials, supports and bath conditions of the problem ``s.problem``."""
    if s.problem == "bilayer":
        mesh = layered_rectangle(s.length_m, [s.passive_thickness_m, s.active_thickness_m], s.nx,
                                 [s.ny_passive, s.ny_active])
        layers = list(s.layers())
    else:
        mesh = layered_rectangle(s.length_m, [s.active_thickness_m], s.nx, [s.ny_active])
        layers = [s.layers()[1]]
    # a layer bonded to a rigid base cannot stretch out of plane either
    kinematics = "plane_strain" if s.problem == "substrate_layer" else s.kinematics
    disc = discretise(mesh, layers, kinematics=kinematics, mixing=s.mixing)
    dofs = disc.dofs
    n, b = mesh.n_nodes, mesh.boundaries
    vertex = mesh.vertex_of_node
    loop = boundary_loop(mesh)
    if s.problem == "substrate_layer":
        top_v = vertex[b["top"]]
        fixed = [2 * np.arange(n), 2 * b["bottom"] + 1, dofs.mu_dof(top_v[top_v >= 0])]
    else:
        bath_v = vertex[loop]
        fixed = [dofs.mu_dof(bath_v[bath_v >= 0])]
        if s.problem == "free_block":
            fixed.append(np.array([2 * b["bottom"][0], 2 * b["bottom"][0] + 1, 2 * b["bottom"][-1] + 1]))
        else:
            # the mid-length section is a symmetry plane of the free strip: u_x = 0 on all of it (exact),
            # plus u_y at its bottom. Pinning only three dofs left a rigid rotation resisted by one
            # column of soft elements (scaled singular value 6e-5), and Newton stalled on steep ramps.
            mid = np.flatnonzero(np.isclose(mesh.nodes[:, 0], 0.5 * s.length_m))
            fixed.append(np.concatenate([2 * mid, [2 * b["bottom"][s.nx] + 1]]))
    interface = np.zeros(0, dtype=int)
    if s.problem == "bilayer":
        interface = np.flatnonzero(np.isclose(mesh.nodes[:, 1], s.passive_thickness_m))
        interface = interface[np.argsort(mesh.nodes[interface, 0])]
    return Problem(mesh, disc, np.unique(np.concatenate(fixed)), loop, interface)


def initial_state(disc: Discretisation, fixed: np.ndarray, T_K: float, first_step_K: float = 1.0,
                  min_step_K: float = 1e-3, body_force: np.ndarray | None = None,
                  kernels: tuple = ()) -> np.ndarray:
    """Equilibrium with the bath at ``T_K``, reached from the as-cured state by continuation in temperature.

    The schedules start at 50 C and the body is cured at ``T_CURE_K`` = 323 K:
    starting from the cured state would begin every run with a sudden 0.15 K
    jump. Instead the body starts in drained equilibrium (``mu = 0``
    everywhere) at the first temperature of the schedule.

    The continuation runs on the pointwise twin of ``disc`` (the drained
    projected problem is stiff in its sub-element modes and stalls more than a
    few kelvin from ``T_cure``), with temperature steps that start at
    ``first_step_K``, grow by 1.5 after a success and halve after a failure,
    and a linear extrapolation as Newton's start. A projected ``disc`` then
    gets one drained solve from that state; if it fails, the pointwise state
    is returned and the first transient step absorbs the difference (the two
    differ only in sub-element volume modes). ``body_force`` and ``kernels``
    (gravity and the floor, for the crawler) act throughout; ``fixed`` may hold
    supports that only the drained problem needs (friction vanishes there).

    Raises
    ------
    ConvergenceError
        If a continuation step fails at ``min_step_K``.
    """
    mu_dofs = np.arange(disc.n_dof)[disc.dofs.mu]
    all_fixed = np.union1d(fixed, mu_dofs)
    pointwise = replace(disc, mixing="pointwise")
    U, U_last, T, T_last = np.zeros(disc.n_dof), None, gel.T_CURE_K, None
    step = first_step_K
    while abs(T_K - T) > 1e-12:
        T_next = T + float(np.clip(T_K - T, -step, step))
        guess = U if U_last is None else U + (T_next - T) / (T - T_last) * (U - U_last)
        try:
            U_new = solve_step(pointwise, guess, U, T_next, np.inf, all_fixed, body_force=body_force,
                               kernels=kernels).U
        except ConvergenceError:
            if step <= min_step_K:
                raise
            step = max(0.5 * step, min_step_K)
            continue
        U_last, T_last, U, T = U, T, U_new, T_next
        step *= 1.5
    if U_last is None:  # no continuation step (T_K is T_cure): settle under the loads once
        U = solve_step(pointwise, U, U, float(T_K), np.inf, all_fixed, body_force=body_force, kernels=kernels).U
    if disc.mixing != "pointwise":
        try:
            U = solve_step(disc, U, U, float(T_K), np.inf, all_fixed, body_force=body_force, kernels=kernels).U
        except ConvergenceError as exc:
            log.info("drained %s solve at %.2f K did not converge (%s); starting from the pointwise state",
                     disc.mixing, T_K, str(exc)[:120])
    return U


def stability_report(disc: Discretisation, U: np.ndarray, T_K: float) -> str:
    """One sentence on how close the state is to the gels' spinodal at ``T_K``.

    The Flory-Huggins mixing energy is convex in ``J`` only for
    ``phi > 1 - 1 / (2 chi)``; a state that crosses it can phase-separate, and
    the solver cannot follow it (docs/fea.md, "Open problem: fast heating").
    """
    J = inverse_2x2(deformation_gradient(disc, U))[1] * disc.dofs.stretch_z(U)
    parts = []
    for layer, sel in zip(disc.layers, disc.layer_elements):
        if not sel.size:
            continue
        phi = layer.phi0 / J[sel]
        spinodal = 1.0 - 1.0 / (2.0 * float(layer.chi(T_K)))
        past = int((phi < spinodal).sum())
        parts.append(f"{layer.name}: {past} of {phi.size} points past the spinodal phi < {spinodal:.4f} "
                     f"(smallest phi {float(phi.min()):.4f})")
    return f"last accepted state at {T_K - C_TO_K:.2f} C: " + "; ".join(parts)


def integrate_reporting_spinodal(disc: Discretisation, *args, **kwargs):
    """:func:`fea.fem.stepping.integrate`, with a failure's message extended by :func:`stability_report`."""
    try:
        return integrate(disc, *args, **kwargs)
    except ConvergenceError as exc:
        if getattr(exc, "state", None) is None:
            raise
        U, _, T_fail = exc.state
        raise ConvergenceError(f"{exc}; {stability_report(disc, U, T_fail)}") from None


def simulate_hydrogel(schedule: Schedule, settings: HydrogelSettings) -> Record:
    """Run one test problem over the schedule and return its record (see module docstring)."""
    problem = build_problem(settings)
    mesh, disc, fixed = problem.mesh, problem.disc, problem.fixed
    n = mesh.n_nodes
    n_layers = len(disc.layers)
    min_dt = minimum_step(settings)

    def observe(U: np.ndarray, T_K: float) -> tuple:
        x = mesh.nodes + U[: 2 * n].reshape(n, 2)
        dA = inverse_2x2(deformation_gradient(disc, U))[1] * disc.dV
        areas = [float(dA[mesh.layer == k].sum()) for k in range(n_layers)]
        centroid = np.einsum("eq,eqi->i", dA, np.einsum("qa,eai->eqi", disc.N2, x[mesh.elements])) / dA.sum()
        if settings.problem == "bilayer":
            shape = [areas[1], areas[0], fit_curvature(x[problem.interface])]
        else:
            shape = [sum(areas)]
        return np.array(shape), np.array([centroid[0], centroid[1], 0.0]), x[problem.boundary], \
            disc.dofs.stretch_z(U)

    control = StepControl(initial_dt_s=min_dt, max_dt_s=max(settings.max_dt_s, min_dt), max_dT_K=settings.max_dT_K,
                          rtol=settings.time_rtol)
    grid = schedule.output_grid(settings.output_dt_s)
    thinnest = settings.active_thickness_m if settings.problem != "bilayer" else min(
        settings.active_thickness_m, settings.passive_thickness_m)
    # local error scales: the thinnest layer, R T / 100 for mu, 1 % for the stretch
    error_scale = np.array([thinnest, 0.01 * gel.R_GAS * gel.T_CURE_K, 0.01])[disc.dofs.kind()]
    U0 = initial_state(disc, fixed, float(schedule.temperature_C[0]) + C_TO_K)
    result = integrate_reporting_spinodal(disc, schedule, U0, fixed, grid, observe, control, error_scale)
    names = (("area_active_m2", "area_passive_m2", "curvature_1_per_m") if settings.problem == "bilayer"
             else ("area_m2",))
    obs, stats = result.observations, result.stats()
    stats.update({"dof": int(disc.n_dof), "elements": int(len(mesh.elements)),
                  "stretch_z": [float(o[3]) for o in obs]})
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
