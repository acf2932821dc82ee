"""Judge the verification results and lay them out as table rows (``python -m fea verify``).

Every judged entry of the results carries ``error`` (a non-negative float),
``tolerance`` and ``kind``; :func:`judge` sets its ``passed`` flag to
``error <= tolerance * scale``. Kinds:

* ``verification``: against an independent reference (closed form,
  manufactured solution, converged fine run, the free energy written in
  :mod:`fea.verify.reference`); these are the checks that count;
* ``identity``: an algebraic identity of the discretisation (Galerkin mass
  balance, self-similar half-time ratios). They have a pass flag, and a
  failure means something is broken, but they verify nothing;
* ``report``: numbers shown for information (no flag);
* ``skipped``: not run, with a note (e.g. a feature the solver lacks).
"""

from __future__ import annotations

__all__ = ["judge", "rows", "format_table", "summary", "KIND_LABELS"]

KIND_LABELS = {"verification": "verification", "identity": "identity (not verification)", "report": "report",
               "skipped": "skipped"}


def _judged(entry: dict) -> bool:
    return entry.get("kind") in ("verification", "identity") and "tolerance" in entry and "error" in entry


def judge(entry: dict, scale: float = 1.0) -> None:
    """Set ``entry["passed"]`` (in place) if the entry is judged; scale its tolerance by ``scale``."""
    if _judged(entry):
        entry["passed"] = bool(float(entry["error"]) <= float(entry["tolerance"]) * scale)


def _row(entry: dict, check: str, computed: str, reference: str) -> dict:
    kind = entry.get("kind", "report")
    row = {"check": check, "kind": kind, "computed": computed, "reference": reference,
           "error": entry.get("error"), "tolerance": entry.get("tolerance"), "passed": entry.get("passed"),
           "note": entry.get("note", "")}
    return row


def _pct(x: float) -> str:
    return f"{100 * x:+.4f} %"


def _orders(values) -> str:
    return ", ".join(f"{v:.2f}" for v in values)


def _mms_rows(data: dict) -> list[dict]:
    out = []
    for key, study in data.items():
        if not isinstance(study, dict) or "checks" not in study:
            continue
        for c in study["checks"]:
            if c.get("kind") == "skipped":
                out.append(_row(c, f"MMS {c['name']}", "", ""))
                continue
            levels = study.get("meshes") or [f"{s} steps" for s in study.get("steps", [])]
            out.append(_row(c, f"MMS {c['name']}", _orders(c["orders"]),
                            f"{c['expected']:g} ({'/'.join(str(v) for v in levels)})"))
    return out


def rows(results: dict) -> list[dict]:
    """Table rows of every entry in ``results`` (after :func:`judge`), in a fixed order."""
    out: list[dict] = []
    if "mms" in results:
        out += _mms_rows(results["mms"])
    for c in results.get("material_constants", []):
        out.append(_row(c, c["name"], f"{c['error']:.1e}", "0"))
    for r in results.get("free_swelling", []):
        out.append(_row(r, f"free swelling J at {r['T_C']:g} C (plane strain)",
                        f"{r['volume_ratio_fe']:.10f} ({_pct(r['strain_fe'])})",
                        f"{r['volume_ratio_analytic']:.10f} ({_pct(r['strain_reference'])}, minimum of psi)"))
    for r in results.get("free_swelling_3d", []):
        if r["source"] == "design":
            out.append(_row(r, f"free 3-D swelling {r['T_C']:g} C: minimum of psi vs the strains of docs/design.md",
                            _pct(r["strain_reference"]), _pct(r["strain_design"])))
        elif r["kind"] == "skipped":
            out.append(_row(r, f"free swelling (gen. plane strain) {r['T_C']:g} C", "", _pct(r["strain_reference"])))
        else:
            out.append(_row(r, f"free swelling (gen. plane strain) {r['T_C']:g} C, in/out of plane",
                            f"{_pct(r['strain_fe'])} / {_pct(r['strain_z_fe'])}",
                            _pct(r["strain_reference"]) + " (minimum of psi)"))
    if "kinetics" in results:
        k = results["kinetics"]
        out.append(_row(k, f"kinetics vs Crank's plane-sheet series ({k['step_K']:g} K)",
                        f"max |diff| {k['max_abs_error']:.4f}", "series (D_c from psi)"))
        for c in k.get("half_time_checks", []):
            out.append(_row(c, c["name"], f"{c['value']:.6f}", f"{c['expected']:g}"))
    if "kinetics_richardson" in results:
        for c in results["kinetics_richardson"]["checks"]:
            value = f"{c['value']:.3f}" if "order" in c["name"] else f"max |diff| {c['value']:.4f}"
            out.append(_row(c, f"kinetics, Richardson: {c['name']}", value, f"{c['expected']:g}"))
    if "mass_conservation" in results:
        m = results["mass_conservation"]
        out.append(_row(m, "solvent gained vs boundary flux", f"{m['integrated_flux_mol_per_m']:.6e}",
                        f"{m['solvent_gained_mol_per_m']:.6e}"))
    if "tangent_check" in results:
        t = results["tangent_check"]
        out.append(_row(t, "tangent vs finite differences (plane strain)", f"{t['max_rel_error']:.1e}", "0"))
        g = t.get("generalised_plane_strain")
        if g is not None:
            out.append(_row(g, "tangent vs finite differences (gen. plane strain)",
                            f"{g['max_rel_error']:.1e}" if "max_rel_error" in g else "", "0"))
    for o in results.get("oscillation", []):
        out.append(_row(o, f"mu excursion, {o['material']}, {o['change']}, first step "
                           f"{o['first_step_over_h2_per_Dc']:g} h^2/Dc", f"{o['max_excursion_fraction']:.2e}",
                        f"within [{min(o['mu_start'], o['mu_bath']):.3g}, {max(o['mu_start'], o['mu_bath']):.3g}]"))
    for b in results.get("bilayer", []):
        out.append(_row(b | {"error": b["rel_error"]},
                        f"bilayer {b['T_C']:.2f} C, {b['mesh'][0]}x{b['mesh'][1]}, whole length vs Timoshenko",
                        f"{b['curvature_fe_1_per_m']:.3f} 1/m", f"{b['curvature_timoshenko_1_per_m']:.3f}"))
    for key in ("bilayer_laminate", "bilayer_large"):
        for b in results.get(key, []):
            kin = "PS" if b["kinematics"] == "plane_strain" else "GPS"
            mesh = f"{b['mesh'][0]}x{b['mesh'][1]}" + (" half" if b.get("half_strip") else "")
            label = f"bilayer {b['T_C']:.2f} C, {kin} {mesh}, central half vs "
            if b["kind"] == "skipped":
                out.append(_row(b, label + ("laminate" if key == "bilayer_laminate" else "finer FE"), "", ""))
                continue
            out.append(_row(b, label + b["reference"], f"{b['curvature_fe_1_per_m']:.3f} 1/m",
                            f"{b['curvature_reference_1_per_m']:.3f}"))
    return out


def _result(row: dict) -> str:
    if row["kind"] == "skipped":
        return "skip"
    if row["passed"] is None:
        return "-"
    return "pass" if row["passed"] else "FAIL"


def format_table(table: list[dict]) -> str:
    """Fixed-width text table: check, kind, computed, reference, error, tolerance, result."""
    lines = [("check", "kind", "computed", "reference", "error", "tol", "result")]
    for r in table:
        err = "" if r["error"] is None else f"{float(r['error']):.1e}"
        tol = "" if r["tolerance"] is None or r["kind"] == "report" else f"{float(r['tolerance']):.0e}"
        lines.append((r["check"], KIND_LABELS[r["kind"]], r["computed"], r["reference"] or r["note"], err, tol,
                      _result(r)))
    widths = [max(len(line[i]) for line in lines) for i in range(len(lines[0]))]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(line, widths)).rstrip() for line in lines)


def summary(table: list[dict]) -> dict:
    """Counts per kind, the failed checks and the overall flag (no judged row failed)."""
    out: dict = {}
    for kind in ("verification", "identity"):
        judged = [r for r in table if r["kind"] == kind]
        out[kind] = {"passed": sum(bool(r["passed"]) for r in judged),
                     "failed": sum(r["passed"] is False for r in judged)}
    out["reports"] = sum(r["kind"] == "report" for r in table)
    out["skipped"] = [r["check"] + (f" ({r['note']})" if r["note"] else "") for r in table if r["kind"] == "skipped"]
    out["failed_checks"] = [r["check"] for r in table if r["passed"] is False]
    out["all_passed"] = not out["failed_checks"]
    return out
