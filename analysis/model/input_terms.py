"""Polynomial input terms of the actuator model (docs/design.md, section 7.4, extended).

The dissertation's actuator model is the first-order Taylor expansion of
``r_dot = f(r, u)`` about the limit cycle (its eq. 4.5). Two things break it
on the hydrogel crawler over the full temperature box: the response is
strongly nonlinear in the temperature (the chi and diffusivity sigmoids
around the transition), and a thin gel deswells within minutes, so during
a heating ramp the shape follows the temperature and ``r_dot`` is set by the
ramp's rate ``u_dot`` more than by ``u``. The extension replaces the input
term ``E_u du`` by a polynomial in the input variables and keeps the shape
term as it was:

``r_dot ~ D + E_r dr + sum_k c_k phi_k(w)``

with ``w = (u~)`` or ``w = (u~, v~)``, ``u~ = (u - u_0) / s_u`` and
``v~ = u_dot / s_v`` (centre and scales learned from the training samples),
and ``phi`` every monomial of total degree ``1 .. order``, the rate at most
linear: the form ``r_dot ~ alpha(u) u_dot + beta(u) + E_r dr`` of an
actuator that follows its quasi-static equilibrium (``alpha = d r_eq / d u``)
while it relaxes towards it. Two richer forms were tried on the crawler
(docs/model.md): powers of the rate (fast ramps are short, so few samples have
a large rate; two of seven variants blew up on held-out simulations), and
input monomials multiplying ``dr`` (an input-dependent relaxation ``E_r(u)``:
best on the full box, but on the first shrunk box its free runs diverged, with
displacement errors of 300-7,000 %). Order 1 without the rate is the
dissertation's model.
"""

from __future__ import annotations

import itertools

import numpy as np

__all__ = ["input_exponents", "monomials", "check_candidate_orders", "MAX_INPUT_ORDER"]

MAX_INPUT_ORDER = 4
"""Highest total order accepted (order 4 with the rate has 8 input monomials)."""


def input_exponents(order: int, rate: bool) -> list[tuple[int, int]]:
    """Exponents ``(i, j)`` of ``u~^i v~^j`` with total degree ``1 .. order``, ``j <= 1`` (``j = 0`` without the rate).

    Sorted by degree, then by decreasing ``i``: order 3 with the rate gives
    ``[(1, 0), (0, 1), (2, 0), (1, 1), (3, 0), (2, 1)]``.
    """
    top = 1 if rate else 0
    exps = [(i, j) for i, j in itertools.product(range(order + 1), range(top + 1)) if 1 <= i + j <= order]
    return sorted(exps, key=lambda e: (e[0] + e[1], -e[0]))


def monomials(u_scaled: np.ndarray, v_scaled: np.ndarray | None, exponents: list[tuple[int, int]]) -> np.ndarray:
    """``u~^i v~^j`` for every exponent pair: shape ``u_scaled.shape + (len(exponents),)``.

    ``v_scaled`` may be None when no exponent has ``j > 0``.
    """
    u = np.asarray(u_scaled, dtype=float)
    cols = []
    for i, j in exponents:
        term = u**i
        if j:
            if v_scaled is None:
                raise ValueError("an input-rate term needs the input rate u_dot")
            term = term * np.asarray(v_scaled, dtype=float) ** j
        cols.append(np.broadcast_to(term, u.shape))
    return np.stack(cols, axis=-1) if cols else np.zeros(u.shape + (0,))


def check_candidate_orders(orders, key: str = "candidate orders") -> tuple[int, ...]:
    """Validate candidate input orders; return them as a tuple of int in the given order.

    Raises
    ------
    ValueError
        Naming ``key`` and the value: not a list, fewer than 2 entries, a repeated entry, or an entry
        that is not an integer in ``[1, MAX_INPUT_ORDER]``.
    """
    if isinstance(orders, (str, bytes)) or not hasattr(orders, "__len__"):
        raise ValueError(f"{key} must be a list of integers in [1, {MAX_INPUT_ORDER}], got {orders!r}")
    out = []
    for o in orders:
        if isinstance(o, (bool, np.bool_)) or not isinstance(o, (int, np.integer)) or not 1 <= o <= MAX_INPUT_ORDER:
            raise ValueError(f"{key} = {list(orders)!r}: entry {o!r} is not an integer in [1, {MAX_INPUT_ORDER}]")
        out.append(int(o))
    if len(out) < 2:
        raise ValueError(f"{key} = {list(orders)!r} needs at least 2 distinct orders to choose from "
                         f"(write a single integer to fix the order)")
    if len(set(out)) != len(out):
        raise ValueError(f"{key} = {list(orders)!r} repeats an order; expected distinct integers")
    return tuple(out)
