"""Method of manufactured solutions for the coupled displacement / chemical-potential (/ stretch) problem.

A smooth exact field ``u*(X, t)``, ``mu*(X, t)`` (:class:`Manufactured`:
Green strains up to 4 %, ``J`` from 1.01 to 1.07, ``mu`` from 19 to 40 J/mol) is chosen on a 100 um
square of gel at 310 K; the body force and solvent source that make it an
exact solution come from the strong form, computed here point by point::

    b = -Div P(F*, mu*)                                  (N/m^3, per reference volume)
    s = dC(F*)/dt - Div(M(F*) Grad mu*)                  (mol/(m^3 s))

with ``F* = I + Grad u*``, ``C = (J - phi0) / Omega`` and the reference
mobility ``M = D(T) C / (R T) F^-1 F^-T`` (``J`` includes the out-of-plane
stretch in generalised plane strain). ``P`` is the complex-step derivative
of the free energy of :mod:`fea.verify.reference`, not the solver's stress
function; gradients of the exact fields are complex steps, and the
divergences and ``dC/dt`` are fourth-order central differences at points
``X +- h e_J`` (``h = 1e-3 L``) and times ``t +- k``. MMS verifies the
discretisation (elements, quadrature, assembly, Dirichlet data, Newton,
backward Euler), not the constitutive law, which the free-swelling roots
and the tangent check cover; evaluating ``P`` with
:func:`fea.fem.material.first_piola` would have been acceptable, and the
independent one also catches a mismatch between the two (a 0.1 % error in
``G`` already breaks the orders).

Every boundary node carries the exact displacement and every boundary vertex
the exact ``mu`` (and the out-of-plane stretch is prescribed). The mesh
(:func:`distorted_square`) is ``layered_rectangle`` with its vertices moved
by a smooth map that fixes the boundary: straight-sided, non-affine
quadrilaterals whose areas vary by +-25 %. Errors are relative (over the
norm of the exact field) and integrated with 5 x 5 Gauss points.

The gel (:data:`MMS_GEL`): pNIPAM's ``chi(T)``, ``D(T)`` and ``phi0`` (at 310 K
both sigmoids are 12 % of the way up: ``chi = 0.832``, ``D = 2.1e-11 m^2/s``),
with the network modulus raised from 2.32 kPa to 20 MPa. With pNIPAM's own
``G`` the drained bulk modulus (9.0e7 Pa) is 3.9e4 times the shear modulus
(Poisson's ratio 0.49999): the
pure-displacement Q2 element locks volumetrically, and on meshes of 8 to 32
elements the displacement converges at order 1.2-1.3 in H1 instead of 2
(reported as ``pnipam_locking``, not checked). With ``G = 20 MPa`` the ratio
is 5 (Poisson's ratio 0.41) and the element is in its asymptotic range.

Expected orders (Q2 displacement, Q1 potential):

* ``mu``: 2 in L2, 1 in H1; ``u``: 2 in H1.
* ``u`` in L2: 3 on its own, but in the coupled problem the potential loads
  the displacement like a pressure, and the element-mean error of the Q1
  potential is of order ``h^2``: the L2 error of ``u`` is ``O(h^2)``
  (theory 2, observed 2.0). With a potential that Q1 reproduces exactly
  (linear in X; ``spatial_mu_in_Q1``) ``u`` shows its own order 3.
* Time: backward Euler, order 1 in ``u`` and ``mu`` (``temporal``, a linear
  potential on 16 x 16 elements so that the spatial error stays far below
  the time error).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from fea.fem.assembly import discretise
from fea.fem.elements import gauss_2d, geometry, q1_shape, q2_shape
from fea.fem.material import PNIPAM, GelLayer
from fea.fem.mesh import Mesh, distorted_square
from fea.fem.newton import solve_step
from fea.verify.bending import supports_kinematics
from fea.verify.reference import OMEGA, REF_PNIPAM, R, RefGel, first_piola_2d

__all__ = ["Manufactured", "MMS_GEL", "MMS_LAYER", "MMS_VISCOSITY_PA_S", "distorted_square", "sources", "errors", "solve_manufactured",
           "convergence", "manufactured_solutions", "ORDER_TOLERANCE"]

#: Tolerance on every observed order (against the theoretical order).
ORDER_TOLERANCE = 0.3
#: The gel of the order studies: pNIPAM's chi(T) and D(T) sigmoids and phi0, with the
#: network modulus raised to 20 MPa so that the drained bulk-to-shear ratio is 5 (see the module docstring).
MMS_GEL = RefGel("MMS gel", 2e7, 0.8031, 1.0483, 1e-11, 1e-10)
MMS_LAYER = GelLayer("MMS gel", 2e7, 0.8031, 1.0483)
#: Volume viscosity of the viscous time study, Pa s: its stress eta dJ/dt is then about G times the strain
#: (dJ/dt ~ 1e-5 /s over t_ref = 2000 s), so that the term matters to the solution.
MMS_VISCOSITY_PA_S = 4e10
_T_K = 310.0
_NEWTON = {"tol_residual": 1e-10, "tol_increment": 1e-11}

_H_COMPLEX = 1e-30


@dataclass(frozen=True)
class Manufactured:
    """A smooth exact solution on the square ``[0, L]^2`` (lengths in m, ``mu`` in J/mol).

    ``u*(X, t) = strain L g_u(t) (sin(1.3 x + 0.4) cos(0.9 y) + 0.3 x y, cos(0.7 x) sin(1.1 y + 0.3) - 0.2 x^2)``
    and ``mu*(X, t) = g_mu(t) (mu_mean + mu_amp cos(1.2 x - 0.5) sin(0.8 y + 1.0))``
    with ``x = X / L``, ``y = Y / L``; ``g_u = 1 + r / 2`` and ``g_mu = 1 - r / 2`` with
    ``r = 1 - exp(-t / t_ref)`` when ``time_dependent``, else 1 (a one-signed second
    derivative, so that the backward-Euler error does not cancel at the final time).
    With ``linear_mu`` the potential is ``mu_mean + mu_amp (0.6 x - 0.8 y)`` instead
    (reproduced exactly by Q1 on straight-sided quadrilaterals). ``stretch_z`` is a
    uniform out-of-plane stretch (generalised plane strain, prescribed).
    """

    L: float = 1e-4
    strain: float = 0.03
    mu_mean: float = -20.0
    mu_amp: float = 60.0
    t_ref: float = 2000.0
    time_dependent: bool = False
    linear_mu: bool = False
    stretch_z: float = 1.0

    def _g(self, t):
        if not self.time_dependent:
            return 1.0, 1.0
        r = 1.0 - np.exp(-t / self.t_ref)
        return 1.0 + 0.5 * r, 1.0 - 0.5 * r

    def u(self, X, t: float = 0.0):
        """Displacement (m), shape X.shape; X (..., 2), real or complex."""
        x, y = X[..., 0] / self.L, X[..., 1] / self.L
        gu, _ = self._g(t)
        s = self.strain * self.L * gu
        return np.stack([s * (np.sin(1.3 * x + 0.4) * np.cos(0.9 * y) + 0.3 * x * y),
                         s * (np.cos(0.7 * x) * np.sin(1.1 * y + 0.3) - 0.2 * x * x)], axis=-1)

    def mu(self, X, t: float = 0.0):
        """Chemical potential (J/mol), shape X.shape[:-1]."""
        x, y = X[..., 0] / self.L, X[..., 1] / self.L
        _, gm = self._g(t)
        shape = 0.6 * x - 0.8 * y if self.linear_mu else np.cos(1.2 * x - 0.5) * np.sin(0.8 * y + 1.0)
        return gm * (self.mu_mean + self.mu_amp * shape)


def _grad(f, X: np.ndarray) -> np.ndarray:
    """Complex-step gradient of ``f`` at real points X (..., 2): shape f(X).shape + (2,)."""
    out = []
    for J in range(2):
        Xc = X.astype(complex)
        Xc[..., J] += 1j * _H_COMPLEX
        out.append(np.imag(f(Xc)) / _H_COMPLEX)
    return np.stack(out, axis=-1)


def _divergence(f, X: np.ndarray, h: float) -> np.ndarray:
    """Fourth-order central-difference divergence ``d f_.J / dX_J`` of a field f(X) (..., [2,] 2)."""
    total = 0.0
    for J in range(2):
        e = np.zeros(2)
        e[J] = h
        d = (-f(X + 2 * e) + 8 * f(X + e) - 8 * f(X - e) + f(X - 2 * e)) / (12 * h)
        total = total + d[..., J]
    return total


def exact_state(ms: Manufactured, X: np.ndarray, t: float):
    """``F*`` (..., 2, 2) and ``mu*`` (...) at points X (..., 2)."""
    F = np.eye(2) + _grad(lambda Z: ms.u(Z, t), X)
    return F, ms.mu(X, t)


def _volume_ratio(ms: Manufactured, X: np.ndarray, t: float) -> np.ndarray:
    F, _ = exact_state(ms, X, t)
    return (F[..., 0, 0] * F[..., 1, 1] - F[..., 0, 1] * F[..., 1, 0]) * ms.stretch_z


def _rate(f, t: float, k: float):
    """Fourth-order central difference of ``f`` at ``t`` with step ``k``."""
    return (-f(t + 2 * k) + 8 * f(t + k) - 8 * f(t - k) + f(t - 2 * k)) / (12 * k)


def sources(ms: Manufactured, X: np.ndarray, t: float, T_K: float, gel: RefGel,
            viscosity_Pa_s: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Body force (..., 2) N/m^3 and solvent source (...) mol/(m^3 s) of the exact field at X (..., 2) and t.

    ``t`` only matters for a time-dependent field; the storage rate ``dC/dt`` is
    a fourth-order central difference in time (zero for a steady field). A
    volumetric network viscosity ``eta`` adds the stress ``eta dJ/dt J F^-T``
    (``dJ/dt`` by the same difference), the derivative of the dissipation
    ``eta (dJ/dt)^2 / 2``.
    """
    h = 1e-3 * ms.L
    k = 1e-3 * ms.t_ref
    lz = ms.stretch_z

    def P(Z):
        F, mu = exact_state(ms, Z, t)
        stress = first_piola_2d(F, mu, T_K, gel, lz)
        if viscosity_Pa_s and ms.time_dependent:
            J = _volume_ratio(ms, Z, t)
            J_dot = _rate(lambda tt: _volume_ratio(ms, Z, tt), t, k)
            stress = stress + (viscosity_Pa_s * J_dot * J)[..., None, None] * np.swapaxes(np.linalg.inv(F), -1, -2)
        return stress

    def flux(Z):  # M Grad mu, the negative of the reference solvent flux
        F, _ = exact_state(ms, Z, t)
        J = (F[..., 0, 0] * F[..., 1, 1] - F[..., 0, 1] * F[..., 1, 0]) * lz
        C = (J - gel.phi0) / OMEGA
        Cinv = np.linalg.inv(np.swapaxes(F, -1, -2) @ F)
        g = _grad(lambda W: ms.mu(W, t), Z)
        return (gel.diffusivity(T_K) * C / (R * T_K))[..., None] * (Cinv @ g[..., None])[..., 0]

    body = -_divergence(P, X, h)
    source = -_divergence(flux, X, h)
    if ms.time_dependent:
        source = source + _rate(lambda tt: (_volume_ratio(ms, X, tt) - gel.phi0) / OMEGA, t, k)
    return body, source


def _quadrature_points(disc) -> np.ndarray:
    """Physical coordinates of the assembly's quadrature points, (e, q, 2)."""
    return np.einsum("qa,eai->eqi", disc.N2, disc.mesh.nodes[disc.mesh.elements])


def _interpolate(disc, ms: Manufactured, t: float) -> np.ndarray:
    """The exact field at the nodes (``u``) and vertices (``mu``), and the out-of-plane stretch."""
    mesh = disc.mesh
    n = mesh.n_nodes
    U = np.zeros(disc.n_dof)
    U[: 2 * n] = ms.u(mesh.nodes, t).ravel()
    vertices = np.flatnonzero(mesh.vertex_of_node >= 0)
    U[2 * n + mesh.vertex_of_node[vertices]] = ms.mu(mesh.nodes[vertices], t)
    if disc.n_dof > mesh.n_dof:
        U[disc.n_dof - 1] = ms.stretch_z - 1.0
    return U


def _prescribed(disc) -> np.ndarray:
    """Every boundary displacement and potential (and the out-of-plane stretch)."""
    mesh = disc.mesh
    n = mesh.n_nodes
    bnd = np.unique(np.concatenate([mesh.boundaries[k] for k in ("left", "right", "bottom", "top")]))
    v = mesh.vertex_of_node[bnd]
    extra = np.arange(mesh.n_dof, disc.n_dof)
    return np.unique(np.concatenate([2 * bnd, 2 * bnd + 1, 2 * n + v[v >= 0], extra]))


def errors(mesh: Mesh, U: np.ndarray, ms: Manufactured, t: float) -> dict:
    """Relative errors of ``u`` and ``mu``: L2 norms and H1 seminorms over those of the exact field.

    Integrated with 5 x 5 Gauss points on the isoparametric map.
    """
    pts, w = gauss_2d(5)
    N2, dN2_ref = q2_shape(pts)
    N1, dN1_ref = q1_shape(pts)
    coords = mesh.nodes[mesh.elements]
    dN2, dV = geometry(coords, dN2_ref, dN2_ref, w)
    dN1, _ = geometry(coords, dN2_ref, dN1_ref, w)
    X = np.einsum("qa,eai->eqi", N2, coords)
    n = mesh.n_nodes
    u_e = U[: 2 * n].reshape(n, 2)[mesh.elements]  # (e, 9, 2)
    mu_e = U[2 * n + mesh.vertex_elements]  # (e, 4)
    fields = {
        "u_L2": (np.einsum("qa,eai->eqi", N2, u_e), ms.u(X, t)),
        "u_H1": (np.einsum("eqaJ,eai->eqiJ", dN2, u_e), _grad(lambda Z: ms.u(Z, t), X)),
        "mu_L2": (mu_e @ N1.T, ms.mu(X, t)),
        "mu_H1": (np.einsum("eqaJ,ea->eqJ", dN1, mu_e), _grad(lambda Z: ms.mu(Z, t), X)),
    }

    def norm(f):  # f: (e, q, ...) -> sqrt(int |f|^2 dV)
        return float(np.sqrt(np.sum(np.sum(f.reshape(f.shape[:2] + (-1,)) ** 2, axis=-1) * dV)))

    return {k: norm(h - e) / norm(e) for k, (h, e) in fields.items()}


def solve_manufactured(ms: Manufactured, n: int, T_K: float = _T_K, gel: RefGel = MMS_GEL,
                       layer: GelLayer = MMS_LAYER, steps: int = 0, t_end: float | None = None,
                       mixing: str = "pointwise", viscosity_Pa_s: float = 0.0) -> dict:
    """Solve the manufactured problem on the ``n x n`` distorted mesh; relative errors at the end.

    Parameters
    ----------
    ms : Manufactured
    n : int
        Elements per side.
    T_K : float
        Temperature, K.
    gel : RefGel
        The independent model used for the source terms.
    layer : GelLayer
        The solver's material (the same parameters).
    steps : int
        0: the steady problem (``dt = inf``) at ``t = 0``; otherwise backward-Euler
        steps of ``t_end / steps`` from the exact state at ``t = 0``.
    t_end : float, optional
        s; default ``ms.t_ref``.
    mixing : {"pointwise", "projected"}
        The solver's mixing-energy evaluation (:func:`fea.fem.assembly.discretise`).
    viscosity_Pa_s : float
        Volumetric network viscosity, in the sources and in the solver's material.
    """
    mesh = distorted_square(ms.L, n)
    kw = {"mixing": mixing} if ms.stretch_z == 1.0 else {"kinematics": "generalised_plane_strain", "mixing": mixing}
    disc = discretise(mesh, [replace(layer, volume_viscosity_Pa_s=viscosity_Pa_s)], **kw)
    fixed = _prescribed(disc)
    Xq = _quadrature_points(disc)
    if steps == 0:
        b, s = sources(ms, Xq, 0.0, T_K, gel)
        U = _interpolate(disc, ms, 0.0)
        U = solve_step(disc, U, U, T_K, np.inf, fixed, body_force=b, solvent_source=s, **_NEWTON).U
        return errors(mesh, U, ms, 0.0)
    t_end = ms.t_ref if t_end is None else t_end
    times = np.linspace(0.0, t_end, steps + 1)
    U = _interpolate(disc, ms, 0.0)
    for t0, t1 in zip(times[:-1], times[1:]):
        b, s = sources(ms, Xq, t1, T_K, gel, viscosity_Pa_s)
        # start from the exact state: Newton converges to the discrete solution whatever the start
        U = solve_step(disc, _interpolate(disc, ms, t1), U, T_K, t1 - t0, fixed, body_force=b, solvent_source=s,
                       **_NEWTON).U
    return errors(mesh, U, ms, t_end)


def _orders(values: list[float]) -> list[float]:
    return [float(np.log2(a / b)) for a, b in zip(values[:-1], values[1:])]


def convergence(name: str, ms: Manufactured, expected: dict, meshes=(4, 8, 16, 32), steps=None, n: int = 16,
                kind: str = "verification", gel: RefGel = MMS_GEL, layer: GelLayer = MMS_LAYER,
                **solver) -> dict:
    """Errors and observed orders over a refinement sequence, with a check per expected norm.

    ``steps=None``: steady problems on ``meshes`` (elements per side, each twice
    the last); otherwise backward-Euler runs with ``steps`` (each twice the
    last) on the ``n x n`` mesh. ``expected`` maps norm names (``u_L2``,
    ``u_H1``, ``mu_L2``, ``mu_H1``) to theoretical orders; a check passes if every
    observed order is within ``ORDER_TOLERANCE`` of it. ``solver`` goes to
    :func:`solve_manufactured` (``mixing``, ``viscosity_Pa_s``).
    """
    if steps is None:
        runs = [solve_manufactured(ms, m, gel=gel, layer=layer, **solver) for m in meshes]
        levels = {"meshes": list(meshes)}
    else:
        runs = [solve_manufactured(ms, n, gel=gel, layer=layer, steps=k, **solver) for k in steps]
        levels = {"mesh": n, "steps": list(steps), "t_end_s": ms.t_ref}
    errs = {k: [r[k] for r in runs] for k in runs[0]}
    orders = {k: _orders(v) for k, v in errs.items()}
    checks = [{"name": f"{name}: {norm} order", "orders": orders[norm], "expected": p,
               "error": float(max(abs(o - p) for o in orders[norm])),
               "tolerance": ORDER_TOLERANCE, "kind": kind} for norm, p in expected.items()]
    return {"case": name, **levels, "relative_errors": errs, "orders": orders, "checks": checks}


def manufactured_solutions(quick: bool = False, gps: bool | None = None) -> dict:
    """The MMS studies of ``python -m fea verify`` (see the module docstring).

    Parameters
    ----------
    quick : bool
        Three meshes (4, 8, 16) instead of four, the time study on 12 x 12 with
        2, 4, 8 steps (instead of 16 x 16 with 2 to 16), and no locking report.
    gps : bool, optional
        Include the generalised-plane-strain case; default: if available.
    """
    meshes = (4, 8, 16) if quick else (4, 8, 16, 32)
    coupled = {"u_L2": 2.0, "u_H1": 2.0, "mu_L2": 2.0, "mu_H1": 1.0}
    out = {
        "temperature_K": _T_K, "gel": {"G_Pa": MMS_GEL.G, "chi": MMS_GEL.chi(_T_K), "D_m2_s": MMS_GEL.diffusivity(_T_K),
                                       "phi0": MMS_GEL.phi0},
        "spatial": convergence("space, coupled", Manufactured(), coupled, meshes),
        "spatial_mu_in_Q1": convergence("space, mu in Q1", Manufactured(linear_mu=True), {"u_L2": 3.0, "u_H1": 2.0},
                                        meshes),
        "temporal": convergence("time, backward Euler", Manufactured(time_dependent=True, linear_mu=True),
                                {"u_L2": 1.0, "mu_L2": 1.0}, steps=(2, 4, 8) if quick else (2, 4, 8, 16),
                                n=12 if quick else 16),
        # the plant's defaults: the mixing energy on the Q1 projection of J, and a volume viscosity
        "spatial_projected": convergence("space, coupled, projected mixing", Manufactured(), coupled, meshes,
                                         mixing="projected"),
        "temporal_viscous": convergence("time, backward Euler, volume viscosity",
                                        Manufactured(time_dependent=True, linear_mu=True),
                                        {"u_L2": 1.0, "mu_L2": 1.0}, steps=(2, 4, 8) if quick else (2, 4, 8, 16),
                                        n=12 if quick else 16, mixing="projected",
                                        viscosity_Pa_s=MMS_VISCOSITY_PA_S),
    }
    gps = supports_kinematics() if gps is None else gps
    if gps:
        out["spatial_gps"] = convergence("space, coupled, out-of-plane stretch 1.02",
                                         Manufactured(stretch_z=1.02), coupled, meshes)
    else:
        out["spatial_gps"] = {"case": "space, coupled, out-of-plane stretch 1.02", "checks": [
            {"name": "space, generalised plane strain", "kind": "skipped",
             "note": "discretise() has no kinematics= yet"}]}
    if not quick:
        out["pnipam_locking"] = convergence("space, pNIPAM's own G (locking)", Manufactured(linear_mu=True),
                                            {"u_L2": 3.0, "u_H1": 2.0}, (8, 16, 32), kind="report",
                                            gel=REF_PNIPAM, layer=PNIPAM)
    return out
