"""Forms of the locomotion model (strategy objects for :class:`analysis.model.local.LocomotionModel`).

In phase window ``m`` the body velocity is a Taylor model about the limit
cycle, ``xi_k ~ C_k + B_k dr + G_k drdot + H_k : (dr outer drdot)`` with
``dr = r - theta_r(phi_m)`` and ``drdot = r_dot - mean_window(r_dot)`` (see
:mod:`analysis.model.local`). A form says which terms are fitted, how the window
coefficients are written before they are smoothed across phase, how a query
is turned into regressors and how the local connection is read off:

:class:`KinematicForm` (the default)
    ``C_k = G_k rdot_bar`` and ``B_k = H_k rdot_bar`` (the dissertation's
    eq. 4.3), so ``xi_k ~ (G_k + H_k dr) r_dot`` with no intercept: the
    first-order Taylor model of a principally kinematic system. Smoothed as
    ``G' = G - H theta_r``, the connection affine in ``r`` itself.
:class:`FreeForm`
    All four terms fitted independently. With one low-bandwidth input this
    cannot identify ``G`` (``dr`` and ``drdot`` are collinear in a window).

Regressor arrays have shape (..., p) with ``p = d + d^2`` (kinematic) or
``2 d + d^2`` (free) for ``d`` shape variables; coefficient arrays (..., 1 + p, 3),
intercept row first.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["LocomotionForm", "KinematicForm", "FreeForm", "FORMS", "form_named", "outer_product_terms"]


def outer_product_terms(dr: np.ndarray, rate: np.ndarray) -> np.ndarray:
    """``dr outer rate`` flattened: shape (..., d * d), index ``i * d + j`` for ``dr_i rate_j``."""
    return (dr[..., :, None] * rate[..., None, :]).reshape(dr.shape[:-1] + (dr.shape[-1] * rate.shape[-1],))


class LocomotionForm:
    """The interface of a locomotion form (see the module docstring)."""

    name = "form"
    fit_intercept = True
    #: whether :meth:`regressors` needs the limit cycle's shape and the reference rate at the query phase
    uses_reference = True
    #: whether :meth:`connection` needs a shape (the limit cycle's when the caller gives none)
    connection_needs_shape = True

    def design(self, dr: np.ndarray, r_dot: np.ndarray, rdot_ref: np.ndarray) -> np.ndarray:
        """Fitting regressors (n, p) of a window from ``dr`` (n, d), ``r_dot`` (n, d) and the window mean (d,)."""
        raise NotImplementedError

    def to_smoothed(self, coef: np.ndarray, theta_r: np.ndarray) -> np.ndarray:
        """Window coefficients (M, 1 + p, 3) in the form smoothed across phase; ``theta_r`` (M, d)."""
        raise NotImplementedError

    def regressors(self, r: np.ndarray, r_dot: np.ndarray, theta_r: np.ndarray | None,
                   rdot_ref: np.ndarray | None) -> np.ndarray:
        """Regressors (..., p) of a query for the smoothed coefficients.

        ``r`` and ``r_dot`` (..., d) are the query's shape and shape velocity; ``theta_r`` and
        ``rdot_ref`` (..., d) the limit cycle's shape and the reference rate at its phase (``None``
        when :attr:`uses_reference` is false).
        """
        raise NotImplementedError

    def connection(self, c: np.ndarray, r: np.ndarray | None, d: int) -> np.ndarray:
        """Local connection ``A`` (..., 3, d) from the smoothed coefficients ``c`` (..., 1 + p, 3) at shape ``r``."""
        raise NotImplementedError


@dataclass(frozen=True)
class KinematicForm(LocomotionForm):
    """``xi ~ (G + H dr) r_dot`` per window, no intercept (see the module docstring)."""

    name = "kinematic"
    fit_intercept = False
    uses_reference = False

    def design(self, dr, r_dot, rdot_ref):
        return np.concatenate([r_dot, outer_product_terms(dr, r_dot)], axis=-1)

    def to_smoothed(self, coef, theta_r):
        # G' = G - H theta_r, the connection written as affine in r itself
        # (A(r) ~ -(G' + H r)), which stays smooth in phase where theta_r moves fast.
        d = theta_r.shape[1]
        out = coef.copy()
        H = coef[:, 1 + d:, :].reshape(len(coef), d, d, -1)  # [m, i (dr), j (r_dot), k]
        out[:, 1:1 + d, :] -= np.einsum("mi,mijk->mjk", theta_r, H)
        return out

    def regressors(self, r, r_dot, theta_r, rdot_ref):
        return self.design(r, r_dot, 0.0)

    def connection(self, c, r, d):
        H = c[..., 1 + d:, :].reshape(c.shape[:-2] + (d, d, c.shape[-1]))
        G = c[..., 1:1 + d, :] + np.einsum("...i,...ijk->...jk", r, H)
        return -np.swapaxes(G, -1, -2)


@dataclass(frozen=True)
class FreeForm(LocomotionForm):
    """All of ``C + B dr + G drdot + H : (dr outer drdot)`` fitted per window (see the module docstring)."""

    name = "free"
    fit_intercept = True
    connection_needs_shape = False

    def design(self, dr, r_dot, rdot_ref):
        rate = r_dot - rdot_ref
        return np.concatenate([dr, rate, outer_product_terms(dr, rate)], axis=-1)

    def to_smoothed(self, coef, theta_r):
        return coef

    def regressors(self, r, r_dot, theta_r, rdot_ref):
        return self.design(r - theta_r, r_dot, rdot_ref)

    def connection(self, c, r, d):
        G = c[..., 1 + d:1 + 2 * d, :]  # (..., d, 3)
        return -np.swapaxes(G, -1, -2)


FORMS = {form.name: form for form in (KinematicForm, FreeForm)}
"""The forms by name, as the config's ``model.locomotion_form`` names them."""


def form_named(name: str) -> LocomotionForm:
    """The form called ``name`` ("kinematic" or "free"), or a ValueError naming the known ones."""
    try:
        return FORMS[name]()
    except (KeyError, TypeError):
        raise ValueError(f"locomotion model form must be one of {sorted(FORMS)}, got {name!r}") from None
