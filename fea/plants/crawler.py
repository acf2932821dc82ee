"""The hydrogel crawler plant: two bilayers and a suspended linker on a frictional floor.

``python -m fea simulate --plant crawler --settings S.yaml --schedule W.json --out R.h5``

The body (:mod:`fea.plants.crawler_geometry`) rests on the rigid floor
``y = 0`` (:mod:`fea.fem.contact`: penalty contact, regularised Coulomb
friction ``mu_k = 0.1``) under gravity less buoyancy (``Delta rho g``, 100
kg/m^3 x 9.81 m/s^2, a dead load per reference volume). Every outer surface,
the contact surface included, is in the bath (``mu = 0``). Nothing else holds
it: friction is the only horizontal support during the transient. The
drained start (:func:`fea.plants.hydrogel.initial_state`, at the schedule's
first temperature) has no friction, so one floor node (a quarter of the way along) is held
in x for it alone. Bilayer B lies on the left (x from 0), A on the right
(:mod:`fea.plants.crawler_geometry`): a crawl towards A is a crawl towards +x.

Record: ``shape`` = the element-integrated areas of bilayers A and B (m^2);
``pose`` = the body's centroid x, y (m) and its orientation (rad: the angle of
the line from B's centroid to A's, left to right, zero when cured); ``contours/<segment>``
the deformed boundary of each segment (A, linker, B) and of each bilayer's
layers (``A_passive``, ``A_active``, ``B_passive``, ``B_active``); solver statistics with, at every
output, the contact length, the sliding fraction and the floor's net normal
force (N per m of width; it carries the weight) of the time step that ends
there (outputs interpolate the state between steps, contact forces do not
interpolate), for the whole floor and per segment (``segment_contact_length_m``,
``segment_sliding_fraction``, ``segment_normal_force_N_per_m``: one row per output,
A, linker, B): the gait's footfall diagram (:func:`fea.viz.gait_figure`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fea.core.checkpoint import load_checkpoint, save_checkpoint, simulation_fingerprint
from fea.core.errors import SettingsError
from fea.core.record import Record
from fea.core.resources import ResourceEstimate, fe_estimate
from fea.core.schedule import Schedule
from fea.core.settings import bounded, settings_from_mapping, settings_to_mapping
from fea.fem.assembly import deformation_gradient, discretise, inverse_2x2
from fea.fem.contact import LOBATTO, FloorContact, floor_kernel
from fea.fem.material import R_GAS, T_CURE_K, collective_diffusivity
from fea.fem.mesh import boundary_loop_of
from fea.fem.stepping import C_TO_K, StepControl
from fea.plants.crawler_geometry import (
    ACTIVE,
    PASSIVE,
    SEGMENTS,
    CrawlerGeometry,
    crawler_mesh,
    crawler_mesh_size,
)
from fea.plants.gel_settings import GelSolverSettings
from fea.plants.hydrogel import initial_state, integrate_reporting_spinodal

__all__ = ["CrawlerSettings", "simulate_crawler", "crawler_resources", "GRAVITY_M_S2"]

GRAVITY_M_S2 = 9.81
log = logging.getLogger(__name__)


@dataclass(frozen=True)
class CrawlerSettings(GelSolverSettings, CrawlerGeometry):
    """Geometry, floor, loads and solver settings of the crawler (SI units)."""

    friction_coefficient: float = bounded(0.1, low=0.0, low_open=True, high=2.0,
                                          doc="kinetic Coulomb coefficient mu_k (the only horizontal support): "
                                              "above 0 (without friction nothing holds the body), at most 2 (more "
                                              "than any wet gel on a solid)")
    contact_stiffness_Pa_per_m: float = bounded(1e9, low=1e6, high=1e15,
                                                doc="floor penalty: normal traction per penetration, Pa/m: from 1e6 "
                                                    "(the body's weight, 0.3 Pa, then sinks 0.3 um into the floor) "
                                                    "to 1e15 (1e7 times pAAm's shear modulus over a layer, "
                                                    "the LU's pivots lose their digits)")
    contact_smoothing_m: float = bounded(1e-10, low=1e-13, high=1e-6,
                                         doc="width of the smoothed (softplus) penalty, m: from 1e-13 (sharper is a "
                                             "kink to Newton) to 1 um (the floor would push from a hundredth of a "
                                             "layer away)")
    friction_stick_slip_m: float = bounded(5e-8, low=1e-10, high=1e-5,
                                           doc="elastic slip of a contact point at the friction limit, m (the "
                                               "friction law's regularisation: the stick spring is mu_k p / s_e): "
                                               "from 1e-10 (an atom; a stiffer stick spring than the floor's "
                                               "penalty) to 10 um (more slip than the crawl of a cycle)")
    drag_velocity_m_s: float = bounded(1e-5, low=1e-10, high=1.0,
                                       doc="sliding speed at which the lubrication drag equals the normal traction, "
                                           "m/s: from 1e-10 (a third of the crawl's own 1 um/h; slower, drag "
                                           "would hold every contact) to 1 m/s (no drag at any sliding speed a gel reaches)")
    contact_points_per_edge: int = bounded(5, low=3, high=9,
                                           doc="Gauss-Lobatto contact points on each element edge (3, 5, 7 or 9: the "
                                               "Lobatto rules of fea.fem.contact)")
    net_density_kg_m3: float = bounded(100.0, low=0.0, high=1e4,
                                       doc="density less the bath's (gravity less buoyancy), kg/m^3: from 0 "
                                           "(neutrally buoyant) to 1e4 (far above any hydrogel, about 1.1e3 "
                                           "kg/m^3 in all)")
    # water's viscosity over the layers' thickness (1e-3 Pa s / 100 um): without it a bilayer balanced on one
    # point has no stiffness against tipping over, and quasi-static Newton stalls there (docs/crawler.md)
    bath_drag_Pa_s_per_m: float = bounded(10.0, low=0.0, high=1e6,
                                          doc="viscous drag of the bath on the body's surface: traction per "
                                              "surface velocity, Pa s/m: from 0 (none) to 1e6 (1e5 times water's "
                                              "1e-3 Pa s over 100 um)")
    # tighter than the gel problems' 1e-2 (on the first-cut design doubling 1e-2 moved the motion per cycle by
    # 6.7 %); on the default, 1e-2 and 2e-2 move it by under 0.5 % but save no CPU: Newton works harder on the
    # longer steps (docs/history.md, 2026-12-14, "Speed")
    time_rtol: float = bounded(5e-3, low=1e-6, high=0.1,
                               doc="local error tolerance per step (of the thinnest layer for displacements, "
                                   "of R T / 100 for mu): from 1e-6 (below Newton's increment tolerance, 1e-5 of an element) "
                                   "to 0.1 (an error of a tenth of a layer per step)")

    def __post_init__(self) -> None:
        CrawlerGeometry.__post_init__(self)
        self.check_solver_settings("crawler")
        if self.contact_points_per_edge not in LOBATTO:
            raise SettingsError(f"crawler setting 'contact_points_per_edge' = {self.contact_points_per_edge!r}; "
                                f"expected one of {sorted(LOBATTO)} (Gauss-Lobatto rules)")

    def contact(self) -> FloorContact:
        return FloorContact(self.contact_stiffness_Pa_per_m, self.contact_smoothing_m, self.friction_coefficient,
                            self.friction_stick_slip_m, self.drag_velocity_m_s,
                            bath_drag_Pa_s_per_m=self.bath_drag_Pa_s_per_m,
                            points_per_edge=self.contact_points_per_edge)

    @classmethod
    def from_mapping(cls, mapping: dict | None) -> "CrawlerSettings":
        return settings_from_mapping(cls, mapping, plant="crawler")

    def to_mapping(self) -> dict:
        return settings_to_mapping(self)


def crawler_resources(settings: CrawlerSettings, output_points: int) -> ResourceEstimate:
    """Estimated DOFs and peak memory of a crawler simulation with ``output_points`` outputs, from the settings alone.

    Counts the mesh (:func:`fea.plants.crawler_geometry.crawler_mesh_size`:
    arithmetic on its few blocks, no mesh built) and applies
    :func:`fea.core.resources.fe_peak_memory_gib`.
    """
    size = crawler_mesh_size(settings)
    keys = (f"'element_length_m' = {settings.element_length_m!r}, 'elements_per_layer' = "
            f"{settings.elements_per_layer} (a body {settings.body_length_m * 1e3:.3g} mm long, its thinnest "
            f"layer {settings.element_height_m * settings.elements_per_layer * 1e6:.3g} um)")
    return fe_estimate("crawler", size, settings.kinematics == "generalised_plane_strain", output_points,
                       settings.output_dt_s, keys)


def _first_step(settings: CrawlerSettings, layers) -> float:
    """``min_dt_fraction h^2 / D_c`` with ``h`` the thinnest element (as for the hydrogel problems)."""
    h = settings.element_height_m
    return settings.min_dt_fraction * h**2 / max(collective_diffusivity(T_CURE_K, layer) for layer in layers)


#: the step log's contact figures, for the whole floor and then per segment (SEGMENTS order)
_CONTACT_KEYS = ("contact_length_m", "sliding_fraction", "normal_force_N_per_m")


def _contact_row(stats: dict) -> tuple:
    """One step's contact figures: the whole floor's, then each segment's (:data:`_CONTACT_KEYS` each)."""
    return (tuple(stats[key] for key in _CONTACT_KEYS)
            + tuple(group[key] for group in stats["groups"] for key in _CONTACT_KEYS))


def _contact_on_grid(step_log: list[tuple], grid: np.ndarray) -> dict:
    """Contact statistics of the step that ends at or after each output time (not of interpolated states).

    ``segment_<key>`` holds one row per output of the segments' figures, in :data:`SEGMENTS` order.
    """
    times = np.array([row[0] for row in step_log])
    index = np.minimum(np.searchsorted(times, grid - 1e-9 * np.maximum(1.0, np.abs(grid))), len(times) - 1)
    rows = np.array([step_log[i][1:] for i in index], dtype=float)  # (outputs, 3 + 3 x segments)
    n, out = len(_CONTACT_KEYS), {}
    for k, key in enumerate(_CONTACT_KEYS):
        out["floor_normal_force_N_per_m" if key == "normal_force_N_per_m" else key] = rows[:, k].tolist()
        out[f"segment_{key}"] = rows[:, n + k::n].tolist()
    return out


def _segment_centroids(x: np.ndarray, dA: np.ndarray, segment_of: list[np.ndarray], elements: np.ndarray,
                       N2: np.ndarray) -> tuple[list[float], list[np.ndarray]]:
    """Each segment's area (m^2) and area centroid (m) from the nodes ``x`` (n, 2) and the current
    quadrature weights ``dA`` (e, q): ``det F dV`` deformed, ``dV`` as cured."""
    areas, centroids = [], []
    for sel in segment_of:
        points = np.einsum("qa,eai->eqi", N2, x[elements[sel]])
        areas.append(float(dA[sel].sum()))
        centroids.append(np.einsum("eq,eqi->i", dA[sel], points) / dA[sel].sum())
    return areas, centroids


def simulate_crawler(schedule: Schedule, settings: CrawlerSettings, checkpoint: str | Path | None = None) -> Record:
    """Run the crawler over ``schedule`` (see the module docstring).

    Parameters
    ----------
    schedule : Schedule
    settings : CrawlerSettings
    checkpoint : path, optional
        Where to keep the state at the start of every cycle after the first
        (``schedule.cycle_start_s``): a run finding a checkpoint of this
        simulation there resumes from it, and gives the record, to the last
        bit, of a run that never stopped (:mod:`fea.core.checkpoint`). The
        caller removes it once the record is stored. A progress line is logged
        at every cycle start either way.
    """
    mesh = crawler_mesh(settings)
    layers = settings.layers()
    disc = discretise(mesh, layers, kinematics=settings.kinematics, mixing=settings.mixing)
    n = mesh.n_nodes
    outer = mesh.boundaries["outer"]
    bath = mesh.vertex_of_node[outer]
    fixed = np.unique(disc.dofs.mu_dof(bath[bath >= 0]))
    contact = settings.contact()
    floor = floor_kernel(mesh, contact, disc.elem_dofs.shape[1])
    body_force = np.array([0.0, -settings.net_density_kg_m3 * GRAVITY_M_S2])
    loops = {name: boundary_loop_of(mesh, np.flatnonzero(mesh.segment == k)) for k, name in enumerate(SEGMENTS)}
    for k in (0, 2):  # each bilayer's two layers, for pictures of which layer swells (fea.viz)
        for tag, layer in ((PASSIVE, "passive"), (ACTIVE, "active")):
            loops[f"{SEGMENTS[k]}_{layer}"] = boundary_loop_of(mesh, np.flatnonzero((mesh.segment == k)
                                                                                    & (mesh.layer == tag)))
    segment_of = [mesh.segment == k for k in range(len(SEGMENTS))]
    # the B -> A line as cured, measured as observe() measures it (area centroids), so theta = 0 there
    cured = _segment_centroids(mesh.nodes, disc.dV, segment_of, mesh.elements, disc.N2)[1]
    cured_axis = float(np.arctan2(*(cured[0] - cured[2])[::-1]))
    edge_segment = mesh.segment[floor.edges.element]  # the segment of each outer edge, for the gait's statistics
    step_log: list[tuple] = []  # (t_s, the whole floor's contact figures, each segment's) after every step

    def on_step(U: np.ndarray, U_prev: np.ndarray, dt_s: float, t_s: float) -> None:
        stats = floor.statistics(U, dt_s, edge_groups=edge_segment, n_groups=len(SEGMENTS))
        floor.accept(U, dt_s)  # the friction anchors follow the accepted step
        step_log.append((t_s, *_contact_row(stats)))

    def observe(U: np.ndarray, T_K: float) -> tuple:
        x = mesh.nodes + U[: 2 * n].reshape(n, 2)
        dA = inverse_2x2(deformation_gradient(disc, U))[1] * disc.dV
        areas, centroids = _segment_centroids(x, dA, segment_of, mesh.elements, disc.N2)
        total = sum(areas)
        body = sum(a * c for a, c in zip(areas, centroids)) / total
        axis = centroids[0] - centroids[2]
        angle = float(np.arctan2(axis[1], axis[0]))
        return (np.array([areas[0], areas[2]]), np.array([body[0], body[1], angle - cured_axis]),
                {name: x[loop] for name, loop in loops.items()}, disc.dofs.stretch_z(U))

    min_dt = _first_step(settings, layers)
    control = StepControl(initial_dt_s=min_dt, max_dt_s=max(settings.max_dt_s, min_dt), max_dT_K=settings.max_dT_K,
                          rtol=settings.time_rtol)
    grid = schedule.output_grid(settings.output_dt_s)
    error_scale = np.array([settings.element_height_m * settings.elements_per_layer,
                            0.01 * R_GAS * T_CURE_K, 0.01])[disc.dofs.kind()]
    # the heights are algebraic (the quasi-static balance given mu; suppressalg in SUNDIALS' IDA): a foot that
    # touches down or a bilayer tipping onto its next point kinks them in time, and an error test on them
    # rejected a quarter of the steps; x stays in the test (it carries the friction history, the crawl)
    error_scale[1: 2 * n: 2] = np.inf
    starts = np.asarray(schedule.cycle_start_s, dtype=float)

    def cycle_at(t_s: float) -> int:
        """1-based cycle that a time at or after its start belongs to."""
        return int(np.searchsorted(starts, t_s + 1e-9 * max(1.0, t_s)))

    fingerprint = simulation_fingerprint("crawler", settings.to_mapping(), schedule)
    resume = load_checkpoint(checkpoint, fingerprint) if checkpoint is not None else None
    if resume is None:
        # the drained start has no friction: hold one floor node in x for it
        pin = mesh.boundaries["floor"][len(mesh.boundaries["floor"]) // 4]
        U0 = initial_state(disc, np.union1d(fixed, [2 * pin]), float(schedule.temperature_C[0]) + C_TO_K,
                           body_force=body_force, kernels=(floor,))
        floor.reset(U0)
        on_step(U0, U0, np.inf, float(schedule.time_s[0]))
    else:  # the integrator takes its state from the checkpoint; the floor and the step log come back here
        U0 = resume["U"]
        floor.anchor = resume["anchor"].copy()
        step_log[:] = resume["step_log"]
        log.info("crawler: resuming from the checkpoint at t = %.2f h (cycle %d of %d)", resume["t_s"] / 3600.0,
                 cycle_at(resume["t_s"]), len(starts))

    def on_checkpoint(state: dict) -> None:
        stats = state["stats"]
        if checkpoint is not None:  # first, so that the progress line means the checkpoint is on disk
            save_checkpoint(checkpoint, fingerprint, {**state, "anchor": floor.anchor.copy(),
                                                      "step_log": list(step_log)})
        log.info("crawler: t = %.2f h, cycle %d of %d done (%d steps, %d Newton iterations, %d factorisations)",
                 state["t_s"] / 3600.0, cycle_at(state["t_s"]) - 1, len(starts), stats["steps"],
                 stats["newton_iterations"], stats["factorisations"])

    result = integrate_reporting_spinodal(disc, schedule, U0, fixed, grid, observe, control, error_scale,
                                          body_force=body_force, kernels=(floor,), on_step=on_step,
                                          checkpoint_times=starts[1:], on_checkpoint=on_checkpoint, resume=resume)
    obs, stats = result.observations, result.stats()
    log.info("crawler: t = %.2f h, all %d cycles done (%d steps, %d Newton iterations, %d factorisations)",
             float(schedule.time_s[-1]) / 3600.0, max(len(starts), 1), stats["steps"], stats["newton_iterations"],
             stats["factorisations"])
    stats.update({"dof": int(disc.n_dof), "elements": int(len(mesh.elements)),
                  "stretch_z": [float(o[3]) for o in obs],
                  **_contact_on_grid(step_log, grid)})
    return Record(
        plant="crawler",
        time_s=grid,
        temperature_C=schedule.temperature_at(grid),
        shape=np.stack([o[0] for o in obs]),
        shape_names=("area_A_m2", "area_B_m2"),
        shape_units="m^2",
        pose=np.stack([o[1] for o in obs]),
        pose_units="m, m, rad",
        body_length_m=settings.body_length_m,
        schedule=schedule,
        settings=settings.to_mapping(),
        solver_stats=stats,
        contours={name: np.stack([o[2][name] for o in obs]) for name in loops},
    )
