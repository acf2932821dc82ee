"""Small batched 2x2 tensor helpers shared by the material law, the assembly and the plants."""

from __future__ import annotations

import numpy as np

__all__ = ["det_2x2", "inverse_2x2", "inverse_transpose_2x2"]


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
