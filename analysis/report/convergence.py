"""Richardson extrapolation of a quantity measured on nested discretisations."""

from __future__ import annotations

import math

__all__ = ["richardson"]


def richardson(values: list[float], ratio: float = 2.0) -> dict:
    """Observed order and extrapolated value of three values on discretisations refined by ``ratio`` each time.

    Parameters
    ----------
    values : list of 3 float
        The quantity on the coarse, the middle and the fine discretisation.
    ratio : float
        The refinement ratio between consecutive ones (> 1).

    Returns
    -------
    dict
        ``order`` and ``extrapolated``: both ``nan`` when the differences do not shrink monotonically (no
        order can be observed, and no extrapolation made).
    """
    if len(values) != 3 or not ratio > 1:
        raise ValueError(f"Richardson extrapolation needs 3 values and a ratio > 1; got {len(values)} values "
                         f"and ratio {ratio!r}")
    f1, f2, f3 = values
    d12, d23 = f1 - f2, f2 - f3
    if d12 == 0 or d23 == 0 or d23 / d12 <= 0 or abs(d23) >= abs(d12):
        return {"order": math.nan, "extrapolated": math.nan}
    order = math.log(d12 / d23) / math.log(ratio)
    return {"order": order, "extrapolated": f3 - d23 / (ratio**order - 1)}
