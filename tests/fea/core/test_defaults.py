"""No mutable default arguments anywhere in the project (ruff's B006 and B008, as a test).

A default is evaluated once, when the function is defined, and shared by every
call: ``def f(x=np.zeros(2))`` hands every call the same array, so one call
that writes into it changes the default of the next. A default may be a
literal, a name, an attribute (``DEFAULT_ALPHAS``, ``np.inf``) or a tuple of
those, or a call to a builtin that makes an immutable value (``tuple()``,
``frozenset()``, ``float("inf")``).
"""

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]
SCANNED = ("analysis", "fea", "workflow/scripts", "benchmarks", "tests")
IMMUTABLE_CALLS = {"tuple", "frozenset", "float", "int", "str", "bool", "complex", "bytes", "range"}
MUTABLE_NODES = (ast.List, ast.Dict, ast.Set, ast.ListComp, ast.DictComp, ast.SetComp, ast.GeneratorExp)


def _bad(node: ast.expr) -> str | None:
    """Why the default ``node`` is shared mutable state (B006 or B008), else None."""
    if isinstance(node, MUTABLE_NODES):
        return f"B006 mutable {type(node).__name__.lower()} literal"
    if isinstance(node, ast.Tuple):
        return next((why for why in map(_bad, node.elts) if why), None)
    if isinstance(node, ast.Call):
        name = node.func.id if isinstance(node.func, ast.Name) else None
        if name in IMMUTABLE_CALLS and not any(_bad(a) for a in node.args):
            return None
        return f"B008 call {ast.unparse(node)} evaluated once at definition"
    return None


def mutable_defaults(source: str, filename: str = "<string>") -> list[tuple[str, int, str, str]]:
    """``(file, line, "function(arg=...)", why)`` for every default argument that is shared mutable state."""
    found = []
    for node in ast.walk(ast.parse(source, filename)):
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            continue
        args = node.args
        positional = args.posonlyargs + args.args
        pairs = list(zip(positional[len(positional) - len(args.defaults):], args.defaults))
        pairs += [(a, d) for a, d in zip(args.kwonlyargs, args.kw_defaults) if d is not None]
        name = getattr(node, "name", "lambda")
        for arg, default in pairs:
            why = _bad(default)
            if why:
                found.append((filename, default.lineno, f"{name}({arg.arg}={ast.unparse(default)})", why))
    return found


def test_no_mutable_default_arguments():
    files = [p for d in SCANNED for p in sorted((REPO / d).rglob("*.py"))]
    assert len(files) > 100  # the scan sees the project
    found = [hit for p in files for hit in mutable_defaults(p.read_text(), str(p.relative_to(REPO)))]
    assert found == [], "\n".join(f"{f}:{line}: {sig}: {why}" for f, line, sig, why in found)


@pytest.mark.parametrize("source, flagged", [
    ("import numpy as np\ndef f(x=np.zeros(2)):\n    pass\n", [("f(x=np.zeros(2))", "B008")]),
    ("def f(a, *, opts={}):\n    pass\n", [("f(opts={})", "B006")]),
    ("def f(a=[1, 2], b=(1, [2])):\n    pass\n", [("f(a=[1, 2])", "B006"), ("f(b=(1, [2]))", "B006")]),
    ("g = lambda x=set(): x\n", [("lambda(x=set())", "B008")]),
    ("def f(a=None, b=(1.0, 2.0), c=float('inf'), d=tuple(), e=DEFAULT, f=np.inf, g=-1):\n    pass\n", []),
])
def test_the_scan_flags_shared_defaults(source, flagged):
    assert [(sig, why.split()[0]) for _, _, sig, why in mutable_defaults(source)] == flagged
