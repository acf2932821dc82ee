"""Drained bilayer bending: the FE strip against beam-laminate theory and a mesh-converged FE reference.

A free pNIPAM (top) on pAAm (bottom) strip, 2 mm long, 100 um + 100 um,
``mu = 0`` everywhere (drained), is taken from ``T_cure`` to ``T`` by
continuation; the curvature of the interface is measured

* over its whole length by the slope of the chord angles (the measure of
  :func:`fea.plants.hydrogel.fit_curvature`, the historical number): end
  effects over about one thickness at each end make it about 2 % smaller
  than the interior value at this aspect ratio (length / thickness = 10), and
* over its central half by a least-squares circle through the nodes (the
  interior value that beam theory describes).

Checks (each FE run gives both measures):

* small mismatch (``T_cure - T`` of 0.5, 1 and 2 K): against
  :func:`fea.verify.reference.laminate_curvature` with each layer's drained
  moduli (``G`` and ``K`` from the free energy of :mod:`fea.verify.reference`)
  and isotropic eigenstrain (pNIPAM's free 3-D swelling strain, 0 for
  pAAm), for the kinematics of the FE run: plane strain on full strips of
  16 x (2+2) and 32 x (4+4) elements, generalised plane strain on a half
  strip of 16 x (2+2). Tolerance 1 %: the formula is linear, and the
  differences grow with the mismatch from 3e-4 at 0.5 K to 3e-3 at 2 K.
* large mismatch (41 C and 30 C, swelling strains of 5-8 %): against a half
  strip of 16 x (8+8) elements with the same kinematics (four times the
  thickness resolution of 16 x (2+2), which is what matters; the reference
  itself moves by 5e-5 at 41 C and 1.9e-4 at 30 C when refined to 32 x (8+8)).
  Tolerance 1 %.
* Timoshenko's formula with plane-strain moduli and the plane-strain free
  strain against the whole-length curvature: kept as a report (the
  historical numbers; the laminate check supersedes it).
"""

from __future__ import annotations

import inspect

import numpy as np

from fea.core.errors import ConvergenceError
from fea.fem.assembly import discretise
from fea.fem.material import PAAM, PNIPAM, T_CURE_K
from fea.fem.mesh import layered_rectangle
from fea.fem.newton import solve_step
from fea.verify.reference import (
    REF_PAAM,
    REF_PNIPAM,
    drained_moduli,
    equilibrium_stretch,
    laminate_curvature,
)

__all__ = ["supports_kinematics", "bilayer_curvatures", "continuation", "drained_bilayer_curvature",
           "timoshenko_curvature", "laminate_reference", "chord_curvature", "circle_curvature", "bending_study"]

LAMINATE_TOLERANCE = 0.01
LARGE_TOLERANCE = 0.01


def supports_kinematics() -> bool:
    """True if :func:`fea.fem.assembly.discretise` takes ``kinematics=`` (generalised plane strain)."""
    return "kinematics" in inspect.signature(discretise).parameters


def chord_curvature(points: np.ndarray) -> float:
    """Signed mean curvature (1/m) of a polyline (m, 2) ordered along x: the slope of the chord angle over arc length.

    Least squares over all chords (as :func:`fea.plants.hydrogel.fit_curvature`);
    positive when the line turns counter-clockwise (the ends bend up).
    """
    seg = np.diff(points, axis=0)
    angle = np.unwrap(np.arctan2(seg[:, 1], seg[:, 0]))
    length = np.hypot(seg[:, 0], seg[:, 1])
    return float(np.polyfit(np.cumsum(length) - 0.5 * length, angle, 1)[0])


def circle_curvature(points: np.ndarray) -> float:
    """Signed curvature (1/m) of the least-squares circle through points (m, 2) ordered along x.

    Kasa's algebraic fit ``x^2 + y^2 + a x + b y + c = 0`` on centred, scaled
    coordinates; positive when the points turn counter-clockwise (the ends bend up).
    """
    centre = points.mean(0)
    scale = np.ptp(points[:, 0])
    p = (points - centre) / scale
    A = np.column_stack([p[:, 0], p[:, 1], np.ones(len(p))])
    a, b, c = np.linalg.lstsq(A, -(p**2).sum(1), rcond=None)[0]
    radius = np.sqrt(a * a / 4 + b * b / 4 - c) * scale
    # centre above the chord (b < 0: y_c = -b/2 > 0 in centred coordinates): ends up, positive
    return float(np.sign(-b) / radius)


def bilayer_curvatures(T_K: float, nx: int, ny: int, length_m: float = 2e-3, thickness_m: float = 1e-4,
                       continuation_steps: int = 10, kinematics: str = "plane_strain", half: bool = False) -> dict:
    """Drained equilibrium of the free strip at ``T_K``; curvatures (1/m) over the whole and the central half.

    The strip is pAAm (bottom) and pNIPAM (top), each ``thickness_m`` thick and
    ``ny`` elements through, ``nx`` elements along; one point of the mid
    section is pinned and the top of the mid section cannot move along x.
    With ``half`` only ``x >= L/2`` is modelled (``nx / 2`` elements) with
    the symmetry condition ``u_x = 0`` at ``x = L/2`` (half the cost; no
    whole-length curvature).
    """
    if half and nx % 2:
        raise ValueError(f"a half strip needs an even nx, got {nx}")
    x0 = length_m / 2 if half else 0.0
    mesh = layered_rectangle(length_m - x0, [thickness_m, thickness_m], nx // 2 if half else nx, [ny, ny], x0=x0)
    kw = {} if kinematics == "plane_strain" else {"kinematics": kinematics}
    disc = discretise(mesh, [PAAM, PNIPAM], **kw)
    n = mesh.n_nodes
    mu = 2 * n + np.arange(mesh.n_vertices)
    if half:  # symmetry plane x = L/2: no axial displacement; one point held vertically
        supports = np.concatenate([2 * mesh.boundaries["left"], [2 * mesh.boundaries["left"][0] + 1]])
    else:
        mid_bottom, mid_top = mesh.boundaries["bottom"][nx], mesh.boundaries["top"][nx]
        supports = np.array([2 * mid_bottom, 2 * mid_bottom + 1, 2 * mid_top])
    fixed = np.unique(np.concatenate([supports, mu]))
    U = continuation(disc, fixed, T_K, continuation_steps)
    x = mesh.nodes + U[: 2 * n].reshape(n, 2)
    on = np.flatnonzero(np.isclose(mesh.nodes[:, 1], thickness_m))
    on = on[np.argsort(mesh.nodes[on, 0])]
    central = x[on[np.abs(mesh.nodes[on, 0] - length_m / 2) <= length_m / 4 * (1 + 1e-9)]]
    if half:
        central = np.concatenate([(np.array([length_m, 0.0]) + [-1, 1] * central)[:0:-1], central])
    return {"whole": float("nan") if half else chord_curvature(x[on]), "central": circle_curvature(central),
            "stretch_z": 1.0 + float(U[-1]) if kinematics != "plane_strain" else 1.0}


def continuation(disc, fixed: np.ndarray, T_K: float, steps: int, max_halvings: int = 6) -> np.ndarray:
    """Drained equilibrium at ``T_K`` from the cured state by continuation in temperature.

    ``steps`` equal temperature steps, each started from the linear
    extrapolation of the previous two states; a step whose Newton solve fails
    is halved (up to ``max_halvings`` times) and the next one grows back.

    Raises
    ------
    ConvergenceError
        If a step still fails after ``max_halvings`` halvings.
    """
    free = np.setdiff1d(np.arange(disc.n_dof), fixed)
    U, rate = np.zeros(disc.n_dof), np.zeros(disc.n_dof)  # rate: dU/dT of the last step
    T, dT_max = T_CURE_K, (T_K - T_CURE_K) / steps
    dT, halvings = dT_max, 0
    while (T_K - T) * np.sign(dT_max) > 1e-12:
        dT = float(np.clip(dT, -abs(T_K - T), abs(T_K - T))) if dT_max < 0 else min(dT, T_K - T)
        guess = U.copy()
        guess[free] += rate[free] * dT
        try:
            new = solve_step(disc, guess, U, T + dT, np.inf, fixed, max_iterations=40, tol_residual=1e-10,
                             tol_increment=1e-10).U
        except ConvergenceError:
            halvings += 1
            if halvings > max_halvings:
                raise
            dT /= 2
            continue
        rate, U, T = (new - U) / dT, new, T + dT
        dT = dT_max if abs(2 * dT) >= abs(dT_max) else 2 * dT
        halvings = 0
    return U


def drained_bilayer_curvature(T_K: float, nx: int, ny: int, length_m: float = 2e-3, thickness_m: float = 1e-4,
                              continuation_steps: int = 10) -> float:
    """Plane-strain FE curvature (1/m) of the whole interface (the historical measure)."""
    return bilayer_curvatures(T_K, nx, ny, length_m, thickness_m, continuation_steps)["whole"]


def _drained_plane_strain_modulus(T_K: float, gel) -> float:
    G, K = drained_moduli(T_K, gel)
    lam = K - 2 * G / 3
    return 4 * G * (lam + G) / (lam + 2 * G)


def timoshenko_curvature(T_K: float, active_m: float, passive_m: float) -> float:
    """Size of Timoshenko's bilayer curvature (1/m) with plane-strain moduli and the plane-strain free strain.

    ``E' = 4 G (lambda + G) / (lambda + 2 G)`` (drained, ``lambda = K - 2G/3``)
    and the mismatch ``l - 1`` with ``l`` the plane-strain free-swelling stretch
    of pNIPAM (pAAm does not swell), all from :mod:`fea.verify.reference`.
    """
    mismatch = equilibrium_stretch(T_K, REF_PNIPAM, "plane_strain") - 1.0
    m = passive_m / active_m
    n = _drained_plane_strain_modulus(T_K, REF_PAAM) / _drained_plane_strain_modulus(T_K, REF_PNIPAM)
    h = active_m + passive_m
    return float(abs(6 * mismatch * (1 + m) ** 2 / (h * (3 * (1 + m) ** 2 + (1 + m * n) * (m**2 + 1 / (m * n))))))


def laminate_reference(T_K: float, thickness_m: float, kinematics: str) -> float:
    """Laminate curvature (1/m, signed as the FE fit) of the pAAm/pNIPAM strip at ``T_K``."""
    layers = []
    for gel in (REF_PAAM, REF_PNIPAM):
        G, K = drained_moduli(T_K, gel)
        E, nu = 9 * K * G / (3 * K + G), (3 * K - 2 * G) / (2 * (3 * K + G))
        layers.append((thickness_m, E, nu, equilibrium_stretch(T_K, gel, "isotropic") - 1.0))
    return laminate_curvature(layers, kinematics)


def _entry(T_K: float, kinematics: str, mesh, half: bool) -> dict:
    return {"T_C": T_K - 273.15, "kinematics": kinematics, "mesh": list(mesh), "half_strip": half}


def bending_study(small_steps_K=(0.5, 1.0, 2.0), large_C=(41.0, 30.0), meshes=((16, 2), (32, 4)),
                  reference_mesh=(16, 8), gps_mesh=(16, 2), gps: bool | None = None) -> dict:
    """All bilayer entries of ``python -m fea verify``: one FE run per temperature, mesh and kinematics.

    Returns
    -------
    dict
        ``bilayer``: the whole-length plane-strain curvature against Timoshenko on
        ``meshes`` (reports: the historical numbers); ``bilayer_laminate``: the
        central-half curvature at the small mismatches against the laminate
        formula (plane strain on ``meshes``, generalised plane strain on a half
        strip of ``gps_mesh``); ``bilayer_large``: the central-half curvature at
        the large mismatches against a half strip on ``reference_mesh`` (the same
        kinematics; generalised plane strain on ``gps_mesh``).
    """
    gps = supports_kinematics() if gps is None else gps
    GPS = "generalised_plane_strain"
    timoshenko, laminate, large = [], [], []
    for T_K, small in [(T_CURE_K - d, True) for d in small_steps_K] + [(c + 273.15, False) for c in large_C]:
        steps = 10 if small else 20
        reference = timoshenko_curvature(T_K, 1e-4, 1e-4)
        ref_ps = laminate_reference(T_K, 1e-4, "plane_strain") if small else \
            bilayer_curvatures(T_K, *reference_mesh, continuation_steps=steps, half=True)["central"]
        for nx, ny in meshes:
            fe = bilayer_curvatures(T_K, nx, ny, continuation_steps=steps)
            timoshenko.append({"T_C": T_K - 273.15, "mesh": [nx, ny], "small_mismatch": small,
                               "curvature_fe_1_per_m": fe["whole"], "curvature_timoshenko_1_per_m": -reference,
                               "rel_error": abs(abs(fe["whole"]) / reference - 1), "kind": "report"})
            (laminate if small else large).append(
                _entry(T_K, "plane_strain", (nx, ny), False)
                | {"curvature_fe_1_per_m": fe["central"], "curvature_reference_1_per_m": ref_ps,
                   "reference": "laminate formula" if small else f"FE {reference_mesh[0]}x{reference_mesh[1]}",
                   "error": abs(fe["central"] / ref_ps - 1),
                   "tolerance": LAMINATE_TOLERANCE if small else LARGE_TOLERANCE, "kind": "verification"})
        entry = _entry(T_K, GPS, gps_mesh, True)
        if not gps:
            (laminate if small else large).append(entry | {"kind": "skipped",
                                                           "note": "discretise() has no kinematics= yet"})
            continue
        fe = bilayer_curvatures(T_K, *gps_mesh, continuation_steps=steps, kinematics=GPS, half=True)
        ref = laminate_reference(T_K, 1e-4, GPS) if small else \
            bilayer_curvatures(T_K, *reference_mesh, continuation_steps=steps, kinematics=GPS, half=True)["central"]
        (laminate if small else large).append(
            entry | {"curvature_fe_1_per_m": fe["central"], "curvature_reference_1_per_m": ref,
                     "reference": "laminate formula" if small else f"FE {reference_mesh[0]}x{reference_mesh[1]}",
                     "stretch_z": fe["stretch_z"], "error": abs(fe["central"] / ref - 1),
                     "tolerance": LAMINATE_TOLERANCE if small else LARGE_TOLERANCE, "kind": "verification"})
    return {"bilayer": timoshenko, "bilayer_laminate": laminate, "bilayer_large": large}
