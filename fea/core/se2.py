"""Planar rigid motions SE(2) in coordinates ``g = (x, y, theta)``.

All functions are vectorised over leading axes: a pose array has shape
``(..., 3)`` and a twist (body velocity) array has shape ``(..., 3)`` with
components ``(v_x, v_y, omega)``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["rotation", "adjoint", "inverse", "compose", "relative", "body_velocity", "exp", "accumulate"]


def rotation(theta: np.ndarray) -> np.ndarray:
    """Rotation matrices for angles ``theta`` (rad), shape (..., 2, 2)."""
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)


def adjoint(g: np.ndarray) -> np.ndarray:
    """Adjoint matrices ``Ad_g`` of poses ``g`` (..., 3), shape (..., 3, 3).

    If ``g`` is the pose of frame B in frame A, ``Ad_g`` maps a twist written
    in B to the same twist written in A.
    """
    g = np.asarray(g, dtype=float)
    out = np.zeros(g.shape[:-1] + (3, 3))
    out[..., :2, :2] = rotation(g[..., 2])
    out[..., 0, 2] = g[..., 1]
    out[..., 1, 2] = -g[..., 0]
    out[..., 2, 2] = 1.0
    return out


def inverse(g: np.ndarray) -> np.ndarray:
    """Inverse poses ``g^{-1}``, shape (..., 3)."""
    g = np.asarray(g, dtype=float)
    R_T = np.swapaxes(rotation(g[..., 2]), -1, -2)
    p = -(R_T @ g[..., :2, None])[..., 0]
    return np.concatenate([p, -g[..., 2:3]], axis=-1)


def compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Products ``a b`` of poses (first ``a``, then ``b`` in ``a``'s frame), shape (..., 3)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    p = a[..., :2] + (rotation(a[..., 2]) @ b[..., :2, None])[..., 0]
    return np.concatenate([p, (a[..., 2] + b[..., 2])[..., None]], axis=-1)


def relative(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pose of ``b`` seen from ``a``: ``a^{-1} b``, shape (..., 3)."""
    return compose(inverse(a), b)


def body_velocity(pose: np.ndarray, pose_rate: np.ndarray) -> np.ndarray:
    """Body-frame twist ``(g^{-1} g_dot)^vee`` from coordinate rates.

    Parameters
    ----------
    pose : ndarray, shape (..., 3)
        Poses ``(x, y, theta)``.
    pose_rate : ndarray, shape (..., 3)
        Time derivatives ``(x_dot, y_dot, theta_dot)``.

    Returns
    -------
    ndarray, shape (..., 3)
        ``(v_x, v_y, omega)`` in the body frame.
    """
    R_T = np.swapaxes(rotation(np.asarray(pose)[..., 2]), -1, -2)
    v = (R_T @ np.asarray(pose_rate)[..., :2, None])[..., 0]
    return np.concatenate([v, np.asarray(pose_rate)[..., 2:3]], axis=-1)


def exp(twist: np.ndarray) -> np.ndarray:
    """Exponential map: the pose reached from the identity by a constant body twist in unit time.

    Parameters
    ----------
    twist : ndarray, shape (..., 3)
        ``(v_x, v_y, omega)`` times the duration.

    Returns
    -------
    ndarray, shape (..., 3)
    """
    twist = np.asarray(twist, dtype=float)
    vx, vy, w = twist[..., 0], twist[..., 1], twist[..., 2]
    small = np.abs(w) < 1e-6
    w_safe = np.where(small, 1.0, w)
    # Series for small angles keeps full precision where sin(w)/w loses it.
    s_over_w = np.where(small, 1 - w**2 / 6, np.sin(w) / w_safe)
    c_over_w = np.where(small, w / 2 - w**3 / 24, (1 - np.cos(w)) / w_safe)
    x = s_over_w * vx - c_over_w * vy
    y = c_over_w * vx + s_over_w * vy
    return np.stack([x, y, w], axis=-1)


def accumulate(start: np.ndarray, increments: np.ndarray) -> np.ndarray:
    """Chain body-frame increments: ``g_0 = start``, ``g_{k+1} = g_k increments[k]``.

    Exact composition (no integration error), vectorised with cumulative sums:
    the heading is a running sum and each translation is rotated by the
    heading before it.

    Parameters
    ----------
    start : ndarray, shape (..., 3)
    increments : ndarray, shape (..., m, 3)

    Returns
    -------
    ndarray, shape (..., m + 1, 3)
    """
    increments = np.asarray(increments, dtype=float)
    start = np.broadcast_to(np.asarray(start, dtype=float), increments.shape[:-2] + (3,))
    zero = np.zeros(increments.shape[:-2] + (1,))
    theta = start[..., 2:3] + np.concatenate([zero, np.cumsum(increments[..., 2], axis=-1)], axis=-1)
    steps = (rotation(theta[..., :-1]) @ increments[..., :2, None])[..., 0]
    zero2 = np.zeros(increments.shape[:-2] + (1, 2))
    xy = start[..., None, :2] + np.concatenate([zero2, np.cumsum(steps, axis=-2)], axis=-2)
    return np.concatenate([xy, theta[..., None]], axis=-1)
