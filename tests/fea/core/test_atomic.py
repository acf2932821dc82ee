"""Shared file IO (fea/core/atomic.py), and a scan that every file write of the project goes through it."""

import ast
import json
from pathlib import Path

import pytest

from fea.core.atomic import atomic_path, read_json, write_json_atomic, write_text_atomic

REPO = Path(__file__).resolve().parents[3]
# Everything that writes result files: the packages, the workflow's scripts and the benchmarks.
SCANNED = ("analysis", "fea", "workflow/scripts", "benchmarks")
HELPER = REPO / "fea/core/atomic.py"
WRITE_METHODS = {"write_text", "write_bytes", "savefig"}
DUMPERS = {("json", "dump"), ("yaml", "dump"), ("yaml", "safe_dump"), ("np", "save"), ("np", "savez"),
           ("np", "savetxt"), ("pickle", "dump")}


def _mode(call: ast.Call, position: int) -> str | None:
    """The literal ``mode`` argument of an ``open``-like call (positional at ``position``), else None."""
    if len(call.args) > position and isinstance(call.args[position], ast.Constant):
        return call.args[position].value
    for kw in call.keywords:
        if kw.arg == "mode" and isinstance(kw.value, ast.Constant):
            return kw.value.value
    return None


def _writes(mode: str | None) -> bool:
    return mode is not None and any(c in mode for c in "wax+")


def _target_name(call: ast.Call) -> str | None:
    """The name a write goes to: ``name.write_text(...)``, ``open(name, ...)``, ``h5py.File(name, ...)``."""
    if isinstance(call.func, ast.Attribute) and call.func.attr in WRITE_METHODS - {"savefig"}:
        return call.func.value.id if isinstance(call.func.value, ast.Name) else None
    if call.args and isinstance(call.args[0], ast.Name):
        return call.args[0].id
    return None


def non_atomic_writes(source: str, filename: str = "<string>") -> list[str]:
    """Every file write in ``source`` that does not go to the temporary path of an ``atomic_path`` block.

    Returns
    -------
    list of str
        ``"file:line: what"`` for each offending call.
    """
    tree = ast.parse(source, filename)
    found = []

    def visit(node: ast.AST, atomic_names: frozenset) -> None:
        if isinstance(node, ast.With):
            names = set(atomic_names)
            for item in node.items:
                call = item.context_expr
                if (isinstance(call, ast.Call) and getattr(call.func, "id", getattr(call.func, "attr", None))
                        == "atomic_path" and isinstance(item.optional_vars, ast.Name)):
                    names.add(item.optional_vars.id)
            atomic_names = frozenset(names)
        if isinstance(node, ast.Call):
            f = node.func
            what = None
            if isinstance(f, ast.Attribute) and f.attr in WRITE_METHODS:
                what = f".{f.attr}()"
            elif isinstance(f, ast.Name) and f.id == "open" and _writes(_mode(node, 1)):
                what = f"open(..., {_mode(node, 1)!r})"
            elif isinstance(f, ast.Attribute) and f.attr == "open" and _writes(_mode(node, 0)):
                what = f".open({_mode(node, 0)!r})"
            elif (isinstance(f, ast.Attribute) and f.attr == "File" and _writes(_mode(node, 1) or "r")
                  and _mode(node, 1) not in (None, "r")):
                what = f"h5py.File(..., {_mode(node, 1)!r})"
            elif isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name) and (f.value.id, f.attr) in DUMPERS:
                if not (f.attr == "safe_dump" and len(node.args) < 2):  # yaml.safe_dump(doc) returns text
                    what = f"{f.value.id}.{f.attr}()"
            if what is not None and _target_name(node) not in atomic_names:
                found.append(f"{filename}:{node.lineno}: {what}")
        for child in ast.iter_child_nodes(node):
            visit(child, atomic_names)

    visit(tree, frozenset())
    return found


def test_every_project_write_is_atomic():
    files = [p for d in SCANNED for p in sorted((REPO / d).rglob("*.py")) if p != HELPER]
    assert len(files) > 40  # the scan sees the packages
    assert {"bench_rerun.py", "kill_test.py", "sample_efficiency.py"} <= {p.name for p in files}  # and the benchmarks
    offending = [hit for p in files for hit in non_atomic_writes(p.read_text(), str(p.relative_to(REPO)))]
    assert offending == [], "\n".join(offending)


@pytest.mark.parametrize("source, flagged", [
    ("from pathlib import Path\nPath('a.json').write_text('{}')\n", 1),
    ("with open(path, 'w') as fh:\n    fh.write('x')\n", 1),
    ("import json\nwith atomic_path(p) as tmp:\n    with open(tmp, 'w') as fh:\n        json.dump({}, fh)\n", 1),
    ("import h5py\nh5py.File(path, 'w')\n", 1),
    ("import h5py\nh5py.File(path, 'r')\nh5py.File(path)\n", 0),
    ("with atomic_path(out) as tmp:\n    tmp.write_text('x')\n    fig.savefig(tmp)\n", 0),
    ("with atomic_path(out) as tmp:\n    other.write_text('x')\n", 1),
    ("fig.savefig('plot.png')\n", 1),
    ("import yaml\ntext = yaml.safe_dump({})\n", 0),
])
def test_the_scan_finds_direct_writes(source, flagged):
    assert len(non_atomic_writes(source)) == flagged, non_atomic_writes(source)


def test_json_round_trip_and_formats(tmp_path):
    doc = {"b": [1.0, 0.1 + 0.2], "a": {"nested": None}}
    write_json_atomic(tmp_path / "sub" / "doc.json", doc)
    text = (tmp_path / "sub" / "doc.json").read_text()
    assert text.index('"a"') < text.index('"b"') and text.endswith("}\n")
    assert read_json(tmp_path / "sub" / "doc.json") == doc
    assert read_json(tmp_path / "sub" / "doc.json")["b"][1] == 0.30000000000000004  # full precision
    write_json_atomic(tmp_path / "one.json", doc, indent=None, sort_keys=False)
    assert (tmp_path / "one.json").read_text() == json.dumps(doc) + "\n"
    assert sorted(p.name for p in tmp_path.rglob("*") if p.is_file()) == ["doc.json", "one.json"]  # no temp left


def test_a_failed_write_leaves_the_old_file(tmp_path):
    target = tmp_path / "doc.json"
    write_text_atomic(target, "old\n")
    with pytest.raises(TypeError):
        write_json_atomic(target, {"x": object()})  # not serialisable: fails before anything is written
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("killed mid-write")
    assert target.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["doc.json"]  # no temporary file left


def test_atomic_files_get_the_mode_of_an_ordinary_write(tmp_path):
    import os
    import stat

    from fea.core.atomic import write_json_atomic

    old = os.umask(0o022)
    try:
        write_json_atomic(tmp_path / "a.json", {"x": 1})
        (tmp_path / "plain.txt").write_text("x")
    finally:
        os.umask(old)
    mode = stat.S_IMODE((tmp_path / "a.json").stat().st_mode)
    assert mode == stat.S_IMODE((tmp_path / "plain.txt").stat().st_mode) == 0o644  # not mkstemp's 0600
