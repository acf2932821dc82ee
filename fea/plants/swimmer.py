"""The analytic stand-in plant: Purcell's three-link swimmer with sluggish joints.

Geometry and mechanics (docs/design.md, section 6)
-----------------------------------------
Three equal links of length ``l = 1/3`` (total length 1), resistive-force
drag per unit length with longitudinal coefficient 1 and lateral coefficient
``drag_ratio`` (default 2). The body frame sits at the centre of the middle
link, aligned with it. The left link is at ``T(-l/2) R(-alpha1) T(-l/2)`` from
the body frame and the right link at ``T(l/2) R(alpha2) T(l/2)``. With no
inertia the drag wrenches sum to zero, which gives the kinematic
reconstruction ``xi = -A(r) r_dot`` with ``r = (alpha1, alpha2)``. At
``r = 0``: ``A = [[0, 0], [1/18, 1/18], [-7/27, 7/27]]`` (rows x, y, theta).

Sluggish joints (the "actuator")
--------------------------------
``alpha_i_dot = c_i (alpha_i_ss(T) - alpha_i)`` with ``alpha_i_ss(T) =
gain_i (T - reference_C)``. The input ``T`` is read in degrees Celsius from the
same schedules as the crawler and time runs in seconds, so the rates are given
per hour (``joint_rate_per_h``) and the swimmer uses the crawler's cycle
ranges: hours-long cycles between 20-41 C and 45-65 C. The defaults (a fast
left joint, 4 /h, and a slow right joint, 1 /h; gains of +0.02 and -0.02
rad/C about 50 C, so the joints bend in opposite senses) make one input trace
a loop in shape space and move the swimmer forward along its body axis, about
+0.16 % of its length per nominal cycle (see README). Like the crawler's
bilayers, the swimmer is straight at the as-cured 50 C and bends most when
cold. Two choices follow from the data-driven model downstream:

* the gain sets the width of the sampled tube in shape space (steady-state
  angles from -0.6 to +0.3 rad over 20-65 C). The model is a first-order
  Taylor model around the limit cycle; with 0.06 rad/C (+-1.35 rad) its
  nominal displacement per cycle came out 21 % low, at 0.02 rad/C about 3 %.
* straight at 50 C puts the hot state at the start of every cycle near
  ``r = 0``, where ``A_x`` vanishes. With the zero at 42.5 C a perturbed
  cycle that followed a hotter one "borrowed" up to 0.5 % body length from
  its open path in shape space, so single transient cycles looked better
  than any periodic gait.

Integration
-----------
The joint ODE is linear with a piecewise-linear input, so ``r(t)`` and
``r_dot(t)`` are evaluated exactly. The pose obeys ``g_dot = g xi^``; since
``xi`` does not depend on ``g`` each step's increment is integrated from the
identity with classical RK4 (all steps at once) and the increments are chained
exactly on SE(2). Steps land on every breakpoint and output time, so the
fourth-order rate holds across the kinks of the input. Units: the swimmer's
length is taken as 1 m so poses are in body lengths (``body_length_m = 1``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from fea.core import se2
from fea.core.errors import SettingsError
from fea.core.record import Record
from fea.core.schedule import Schedule
from fea.core.settings import bounded, settings_from_mapping, settings_to_mapping

__all__ = [
    "SwimmerSettings",
    "link_frames",
    "link_velocity_maps",
    "local_connection",
    "joint_trajectory",
    "simulate_swimmer",
]

LINK = 1.0 / 3.0
SHAPE_NAMES = ("alpha1", "alpha2")
MAX_POSE_STEPS = 500_000
"""Most RK4 pose steps per simulation (output intervals times ``substeps``; about 0.7 GB and 10 s)."""


@dataclass(frozen=True)
class SwimmerSettings:
    """Settings of the three-link swimmer (all keys optional in ``S.yaml``)."""

    drag_ratio: float = bounded(2.0, low=1.0, high=1000.0,
                                doc="lateral / longitudinal drag per unit length: from 1 (isotropic drag, no "
                                    "propulsion) to 1000 (far beyond a slender body's 2)")
    joint_rate_per_h: tuple[float, ...] = bounded((4.0, 1.0), low=1e-3, high=3600.0, length=2,
                                                  doc="joint relaxation rates c_i, 1/h (time constants 1 s to "
                                                      "1000 h, the schedules' step and far beyond a cycle)")
    gain_rad_per_C: tuple[float, ...] = bounded((0.02, -0.02), low=-1.0, high=1.0, length=2,
                                                doc="steady-state joint angle per degree C, rad/C (at most 1 "
                                                    "rad per degree: the links would fold over in a few degrees)")
    reference_C: float = bounded(50.0, low=-100.0, high=200.0,
                                 doc="input at which both steady-state angles are zero, C (a hundred degrees "
                                     "beyond either end of the liquid bath)")
    output_dt_s: float = bounded(120.0, low=0.0, low_open=True, high=1e6,
                                 doc="output grid spacing, s: above 0 (the pose steps are bounded by "
                                     "MAX_POSE_STEPS), at most 1e6 s (11.6 days, longer than any cycle)")
    substeps: int = bounded(4, low=1, high=64, doc="RK4 pose steps per output interval: from 1 to 64 (RK4's "
                                                   "error then 1.7e7 times below one step's; more only costs pose "
                                                   "steps, bounded by MAX_POSE_STEPS)")

    @classmethod
    def from_mapping(cls, mapping: dict | None) -> "SwimmerSettings":
        """Validated settings from a plain mapping (unknown keys are errors)."""
        return settings_from_mapping(cls, mapping, plant="swimmer")

    def to_mapping(self) -> dict:
        """Canonical mapping with every key."""
        return settings_to_mapping(self)


def link_frames(r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Poses of the left and right link centres in the body frame.

    Parameters
    ----------
    r : ndarray, shape (m, 2)
        Joint angles ``(alpha1, alpha2)`` in rad.

    Returns
    -------
    left, right : ndarray, shape (m, 3)
    """
    r = np.atleast_2d(r)
    zeros = np.zeros(len(r))
    half = np.column_stack([np.full(len(r), LINK / 2), zeros, zeros])
    rot1 = np.column_stack([zeros, zeros, -r[:, 0]])
    rot2 = np.column_stack([zeros, zeros, r[:, 1]])
    left = se2.compose(se2.compose(-half, rot1), -half)
    right = se2.compose(se2.compose(half, rot2), half)
    return left, right


def link_velocity_maps() -> tuple[np.ndarray, np.ndarray]:
    """Link body velocities per unit joint rate: ``(h_i^{-1} dh_i/dalpha_i)^vee``.

    They do not depend on the shape: ``(0, l/2, -1)`` for the left link and
    ``(0, l/2, 1)`` for the right one.
    """
    return np.array([0.0, LINK / 2, -1.0]), np.array([0.0, LINK / 2, 1.0])


def local_connection(r: np.ndarray, drag_ratio: float = 2.0) -> np.ndarray:
    """The local connection ``A(r)`` with ``xi = -A(r) r_dot``.

    Parameters
    ----------
    r : ndarray, shape (m, 2) or (2,)
        Joint angles in rad.
    drag_ratio : float
        Lateral over longitudinal drag coefficient.

    Returns
    -------
    ndarray, shape (m, 3, 2) (or (3, 2) for a single shape)
        Rows: body x, y (body lengths per rad) and theta (rad per rad).
    """
    r = np.asarray(r, dtype=float)
    single = r.ndim == 1
    r = np.atleast_2d(r)
    K = np.diag([LINK, drag_ratio * LINK, drag_ratio * LINK**3 / 12.0])
    left, right = link_frames(r)
    J_left, J_right = link_velocity_maps()
    ad_left = se2.adjoint(se2.inverse(left))
    ad_right = se2.adjoint(se2.inverse(right))
    ad_left_T = np.swapaxes(ad_left, -1, -2)
    ad_right_T = np.swapaxes(ad_right, -1, -2)
    # Drag wrenches of all links, pulled back to the body frame, must sum to zero.
    M = K + ad_left_T @ K @ ad_left + ad_right_T @ K @ ad_right
    N = np.stack([ad_left_T @ (K @ J_left), ad_right_T @ (K @ J_right)], axis=-1)
    A = np.linalg.solve(M, N)
    return A[0] if single else A


def _segment_coefficients(schedule: Schedule, settings: SwimmerSettings):
    """Per-breakpoint joint state and per-segment steady-state slope (all in s)."""
    c = np.asarray(settings.joint_rate_per_h) / 3600.0
    gain = np.asarray(settings.gain_rad_per_C)
    t, T = schedule.time_s, schedule.temperature_C
    slope = np.diff(T) / np.diff(t)  # C/s per segment
    a0 = gain * (T[:-1, None] - settings.reference_C)  # (k, 2) steady state at segment start
    a1 = gain * slope[:, None]  # (k, 2) steady-state rate
    r_nodes = np.empty((len(t), 2))
    r_nodes[0] = gain * (T[0] - settings.reference_C)  # start at rest, in equilibrium
    decay = np.exp(-c * np.diff(t)[:, None])
    for k in range(len(t) - 1):
        offset = r_nodes[k] - a0[k] + a1[k] / c
        tau = t[k + 1] - t[k]
        r_nodes[k + 1] = a0[k] + a1[k] * tau - a1[k] / c + offset * decay[k]
    return c, a0, a1, r_nodes


def joint_trajectory(schedule: Schedule, settings: SwimmerSettings, t: np.ndarray):
    """Exact joint angles and rates at times ``t``.

    Parameters
    ----------
    schedule : Schedule
    settings : SwimmerSettings
    t : ndarray, shape (m,)
        Times in s inside the schedule.

    Returns
    -------
    r, r_dot : ndarray, shape (m, 2)
        Angles (rad) and rates (rad/s).
    """
    t = np.asarray(t, dtype=float)
    c, a0, a1, r_nodes = _segment_coefficients(schedule, settings)
    seg = np.clip(np.searchsorted(schedule.time_s, t, side="right") - 1, 0, len(a0) - 1)
    tau = (t - schedule.time_s[seg])[:, None]
    offset = (r_nodes[seg] - a0[seg] + a1[seg] / c) * np.exp(-c * tau)
    r = a0[seg] + a1[seg] * tau - a1[seg] / c + offset
    r_dot = a1[seg] - c * offset
    return r, r_dot


def _body_velocity(schedule: Schedule, settings: SwimmerSettings, t: np.ndarray) -> np.ndarray:
    r, r_dot = joint_trajectory(schedule, settings, t)
    return -(local_connection(r, settings.drag_ratio) @ r_dot[:, :, None])[..., 0]


def _rk4_increments(xi_a: np.ndarray, xi_m: np.ndarray, xi_b: np.ndarray, h: np.ndarray) -> np.ndarray:
    """RK4 increments from the identity of ``q_dot = (R(q_theta) xi_xy, xi_theta)``."""

    def rate(q_theta, xi):
        R = se2.rotation(q_theta)
        return np.column_stack([(R @ xi[:, :2, None])[:, :, 0], xi[:, 2]])

    h = h[:, None]
    k1 = xi_a.copy()
    k2 = rate(0.5 * h[:, 0] * k1[:, 2], xi_m)
    k3 = rate(0.5 * h[:, 0] * k2[:, 2], xi_m)
    k4 = rate(h[:, 0] * k3[:, 2], xi_b)
    return h * (k1 + 2 * k2 + 2 * k3 + k4) / 6.0


def simulate_swimmer(schedule: Schedule, settings: SwimmerSettings) -> Record:
    """Simulate the swimmer over the whole schedule.

    Parameters
    ----------
    schedule : Schedule
        Input breakpoints (s, C) and pass-through cycle metadata.
    settings : SwimmerSettings

    Returns
    -------
    Record
        Output on the uniform grid of spacing ``settings.output_dt_s``: shape
        ``(alpha1, alpha2)`` in rad and pose in body lengths, starting at the
        origin aligned with the x axis.
    """
    start = time.perf_counter()
    grid = schedule.output_grid(settings.output_dt_s, key="swimmer setting 'output_dt_s'")
    nodes = np.union1d(grid, schedule.time_s)
    sub = settings.substeps
    if (len(nodes) - 1) * sub > MAX_POSE_STEPS:
        raise SettingsError(
            f"swimmer settings 'output_dt_s' = {settings.output_dt_s!r} s and 'substeps' = {sub} give "
            f"{len(nodes) - 1} intervals x {sub} = {(len(nodes) - 1) * sub} pose steps over this schedule "
            f"({schedule.duration_s:.6g} s, {len(schedule.time_s)} breakpoints); at most {MAX_POSE_STEPS} "
            "are allowed: raise output_dt_s or lower substeps"
        )
    frac = np.arange(sub) / sub
    step_start = (nodes[:-1, None] + np.diff(nodes)[:, None] * frac).ravel()
    step_end = np.append(step_start[1:], nodes[-1])
    h = step_end - step_start
    xi = _body_velocity(schedule, settings, np.concatenate([step_start, step_start + h / 2, step_end]))
    xi_a, xi_m, xi_b = np.split(xi, 3)
    pose_steps = se2.accumulate(np.zeros(3), _rk4_increments(xi_a, xi_m, xi_b, h))
    at_grid = np.searchsorted(np.append(step_start, nodes[-1]), grid)
    r, _ = joint_trajectory(schedule, settings, grid)
    stats = {
        "pose_steps": int(len(h)),
        "wall_time_s": time.perf_counter() - start,
    }
    return Record(
        plant="swimmer",
        time_s=grid,
        temperature_C=schedule.temperature_at(grid),
        shape=r,
        shape_names=SHAPE_NAMES,
        shape_units="rad",
        pose=pose_steps[at_grid],
        pose_units="m, m, rad",
        body_length_m=1.0,
        schedule=schedule,
        settings=settings.to_mapping(),
        solver_stats=stats,
    )
