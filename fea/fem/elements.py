"""Q2/Q1 quadrilaterals: reference shape functions, Gauss quadrature, batched 2x2 tensor helpers, the dof map.

Node order as in :mod:`fea.fem.mesh`. All arrays are evaluated once at the
quadrature points and reused by the assembly. :class:`DofMap` places every
unknown (two displacements per node, a potential per vertex, the out-of-plane
stretch) in the global vector.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["gauss_2d", "q2_shape", "q1_shape", "geometry", "det_2x2", "inverse_2x2", "inverse_transpose_2x2", "DofMap"]

_Q2_1D_NODES = np.array([-1.0, 1.0, 0.0])  # 1-D index of the element's nodes: 0 (-1), 1 (+1), 2 (0)
_Q2_INDEX = np.array([(0, 0), (1, 0), (1, 1), (0, 1), (2, 0), (1, 2), (2, 1), (0, 2), (2, 2)])
_Q1_INDEX = np.array([(0, 0), (1, 0), (1, 1), (0, 1)])


def det_2x2(F: np.ndarray) -> np.ndarray:
    """Determinants of stacked 2x2 matrices, shape (...,) from (..., 2, 2)."""
    return F[..., 0, 0] * F[..., 1, 1] - F[..., 0, 1] * F[..., 1, 0]


def inverse_2x2(F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverse (..., 2, 2) and determinant (...) of stacked 2x2 matrices."""
    J = det_2x2(F)
    inv = np.empty_like(F)
    inv[..., 0, 0], inv[..., 1, 1] = F[..., 1, 1], F[..., 0, 0]
    inv[..., 0, 1], inv[..., 1, 0] = -F[..., 0, 1], -F[..., 1, 0]
    return inv / J[..., None, None], J


def inverse_transpose_2x2(F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Determinant (...) and inverse transpose ``F^-T`` (..., 2, 2) of stacked 2x2 matrices."""
    inv, J = inverse_2x2(F)
    return J, np.swapaxes(inv, -1, -2)


def gauss_2d(order: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Tensor Gauss-Legendre points (q, 2) and weights (q,) on [-1, 1]^2."""
    x, w = np.polynomial.legendre.leggauss(order)
    X, Y = np.meshgrid(x, x)
    W = np.outer(w, w)
    return np.column_stack([X.ravel(), Y.ravel()]), W.ravel()


def _lagrange_quadratic(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """1-D quadratic Lagrange basis on nodes (-1, +1, 0) and derivatives, shape (3, len(t))."""
    N = np.array([0.5 * t * (t - 1), 0.5 * t * (t + 1), 1 - t**2])
    dN = np.array([t - 0.5, t + 0.5, -2 * t])
    return N, dN


def q2_shape(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Biquadratic shape functions (q, 9) and reference gradients (q, 9, 2) at points (q, 2)."""
    Nx, dNx = _lagrange_quadratic(points[:, 0])
    Ny, dNy = _lagrange_quadratic(points[:, 1])
    a, b = _Q2_INDEX[:, 0], _Q2_INDEX[:, 1]
    N = (Nx[a] * Ny[b]).T
    dN = np.stack([(dNx[a] * Ny[b]).T, (Nx[a] * dNy[b]).T], axis=-1)
    return N, dN


def q1_shape(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bilinear shape functions (q, 4) and reference gradients (q, 4, 2) at points (q, 2)."""
    sx = np.array([-1.0, 1.0])
    a, b = _Q1_INDEX[:, 0], _Q1_INDEX[:, 1]
    x, y = points[:, 0:1], points[:, 1:2]
    N = 0.25 * (1 + sx[a] * x) * (1 + sx[b] * y)
    dN = np.stack([0.25 * sx[a] * (1 + sx[b] * y), 0.25 * (1 + sx[a] * x) * sx[b]], axis=-1)
    return N, dN


def geometry(coords: np.ndarray, dN_geom: np.ndarray, dN_ref: np.ndarray,
             weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Physical gradients and integration weights of an isoparametric Q2 map.

    Parameters
    ----------
    coords : ndarray, shape (e, 9, 2)
        Element node coordinates (reference configuration), m.
    dN_geom : ndarray, shape (q, 9, 2)
        Reference gradients of the Q2 functions that map the element.
    dN_ref : ndarray, shape (q, n, 2)
        Reference gradients of the functions whose physical gradients are wanted.
    weights : ndarray, shape (q,)

    Returns
    -------
    dN : ndarray, shape (e, q, n, 2)
        Gradients with respect to the reference coordinates, 1/m.
    dV : ndarray, shape (e, q)
        ``det(dX/dxi) * weight`` (m^2 per unit thickness).

    Raises
    ------
    ValueError
        If an element is inverted or degenerate (non-positive Jacobian).
    """
    jac = np.einsum("ena,qnb->eqab", coords, dN_geom)
    det = det_2x2(jac)
    if np.any(det <= 0):
        e = int(np.argwhere(det <= 0)[0, 0])
        raise ValueError(f"element {e} has a non-positive Jacobian {float(det.min())!r}; check the node order")
    inv, _ = inverse_2x2(jac)
    dN = np.einsum("qnb,eqba->eqna", dN_ref, inv)
    return dN, det * weights


@dataclass(frozen=True)
class DofMap:
    """Where each unknown sits in the global vector ``U``.

    Attributes
    ----------
    n_nodes, n_vertices : int
    stretch : int or None
        Index of the out-of-plane stretch unknown (generalised plane strain), else None.
    """

    n_nodes: int
    n_vertices: int
    stretch: int | None

    @property
    def n_dof(self) -> int:
        return 2 * self.n_nodes + self.n_vertices + (self.stretch is not None)

    @property
    def u(self) -> slice:
        return slice(0, 2 * self.n_nodes)

    @property
    def mu(self) -> slice:
        return slice(2 * self.n_nodes, 2 * self.n_nodes + self.n_vertices)

    def mu_dof(self, vertex) -> np.ndarray:
        """Global index of the potential at vertex index ``vertex``."""
        return 2 * self.n_nodes + np.asarray(vertex)

    def kind(self) -> np.ndarray:
        """0 for displacements, 1 for potentials, 2 for the stretch; shape (n_dof,)."""
        out = np.zeros(self.n_dof, dtype=int)
        out[self.mu] = 1
        if self.stretch is not None:
            out[self.stretch] = 2
        return out

    def stretch_z(self, U: np.ndarray) -> float:
        """Out-of-plane stretch of state ``U``."""
        return 1.0 if self.stretch is None else 1.0 + float(U[self.stretch])
