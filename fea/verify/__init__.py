"""Verification suite of the gel solver (``python -m fea verify``, docs/design.md, section 5.3).

Every check compares the solver with a reference that does not use the code
it checks, and has a tolerance and a pass flag; :func:`run` collects them,
judges them (:mod:`fea.verify.table`) and the CLI prints a table, writes
JSON and exits 1 if any check fails.

Groups (``--only`` names) and their JSON keys:

* ``mms`` (:mod:`fea.verify.mms`): manufactured solutions of the coupled
  ``u``-``mu`` problem on a distorted mesh; observed orders in space (also
  with an out-of-plane stretch, generalised plane strain) and in time.
* ``free_swelling`` (:mod:`fea.verify.swelling`): the FE free block against the
  minimum of the free energy written in :mod:`fea.verify.reference`, in
  plane strain (``free_swelling``) and generalised plane strain / free 3-D
  swelling (``free_swelling_3d``, also against the strains of docs/design.md); the
  solver's material constants (``material_constants``).
* ``kinetics`` (:mod:`fea.verify.transient`): a layer on a rigid base after a
  small bath step against Crank's series (``kinetics``) and a
  Richardson-extrapolated fine reference (``kinetics_richardson``); the
  half-time ratios are identities.
* ``mass_conservation``: an identity (Galerkin mass balance), reported.
* ``tangent_check`` (:mod:`fea.verify.tangent`): the consistent tangent against
  finite differences.
* ``oscillation``: the no-oscillation bound for pNIPAM and pAAm.
* ``bilayer`` (:mod:`fea.verify.bending`): drained bilayer curvature against the
  laminate formula at small mismatch (``bilayer_laminate``) and a finer FE
  run at large mismatch (``bilayer_large``), per kinematics; the whole-length
  comparison with Timoshenko is kept as a report (``bilayer``).
"""

from __future__ import annotations

from typing import Callable

from fea.verify.bending import bending_study, drained_bilayer_curvature, timoshenko_curvature
from fea.verify.mms import manufactured_solutions
from fea.verify.swelling import free_swelling, free_swelling_3d, material_constants
from fea.verify.table import format_table, judge, rows, summary
from fea.verify.tangent import tangent_check
from fea.verify.transient import (crank_series, kinetics, kinetics_richardson, mass_conservation, oscillation,
                                  swell_layer)
from fea.fem.material import PAAM, PNIPAM

__all__ = ["CHECKS", "run", "run_all", "crank_series", "swell_layer", "free_swelling", "free_swelling_3d",
           "material_constants", "kinetics", "kinetics_richardson", "mass_conservation", "tangent_check",
           "oscillation", "drained_bilayer_curvature", "timoshenko_curvature", "bending_study",
           "manufactured_solutions", "format_table"]


def _mms(quick: bool) -> dict:
    return {"mms": manufactured_solutions(quick=quick)}


def _free_swelling(quick: bool) -> dict:
    temps = (20, 41, 65) if quick else (20, 30, 41, 45, 50, 60, 65)
    return {"free_swelling": free_swelling(temps), "free_swelling_3d": free_swelling_3d(),
            "material_constants": material_constants()}


def _kinetics(quick: bool) -> dict:
    if quick:
        return {"kinetics": kinetics()}
    return {"kinetics": kinetics(), "kinetics_richardson": kinetics_richardson()}


def _mass(quick: bool) -> dict:
    return {"mass_conservation": mass_conservation()}


def _tangent(quick: bool) -> dict:
    return {"tangent_check": tangent_check(states=1 if quick else 3)}


def _oscillation(quick: bool) -> dict:
    factors = (0.2, 1.0, 0.02)
    return {"oscillation": oscillation(first_step_factors=factors)
            + oscillation(first_step_factors=factors, layer=PAAM, bath_mu=-0.5)
            + oscillation(first_step_factors=factors, layer=PNIPAM, bath_mu=-0.5)}


def _bilayer(quick: bool) -> dict:
    if quick:
        return bending_study(small_steps_K=(1.0,), large_C=(), meshes=((16, 2),))
    return bending_study()


#: Check groups in table order: name -> function(quick) returning top-level JSON entries.
CHECKS: dict[str, Callable[[bool], dict]] = {
    "mms": _mms, "free_swelling": _free_swelling, "kinetics": _kinetics, "mass_conservation": _mass,
    "tangent_check": _tangent, "oscillation": _oscillation, "bilayer": _bilayer,
}


def run(only=None, quick: bool = False, tolerance_scale: float = 1.0) -> dict:
    """Run the check groups ``only`` (default: all), judge them and add the table.

    Parameters
    ----------
    only : iterable of str, optional
        Names from :data:`CHECKS`.
    quick : bool
        Cheaper settings (fewer meshes, temperatures and states; for tests).
    tolerance_scale : float
        Every tolerance is multiplied by it (0 forces every inexact check to fail).

    Returns
    -------
    dict
        The entries of each group (see the module docstring), ``checks`` (the
        table rows) and ``summary`` (counts, failed checks, ``all_passed``).

    Raises
    ------
    ValueError
        For an unknown group name.
    """
    names = list(CHECKS) if only is None else list(only)
    unknown = sorted(set(names) - set(CHECKS))
    if unknown:
        raise ValueError(f"unknown verification check(s) {unknown}; choose from {list(CHECKS)}")
    results: dict = {}
    for name in CHECKS:
        if name in names:
            results |= CHECKS[name](quick)
    _judge_all(results, tolerance_scale)
    table = rows(results)
    results["checks"] = table
    results["summary"] = summary(table)
    results["settings"] = {"only": names, "quick": quick, "tolerance_scale": tolerance_scale}
    return results


def _judge_all(node, scale: float) -> None:
    if isinstance(node, dict):
        judge(node, scale)
        for value in node.values():
            _judge_all(value, scale)
    elif isinstance(node, list):
        for value in node:
            _judge_all(value, scale)


def run_all() -> dict:
    """Every check at its full setting."""
    return run()
