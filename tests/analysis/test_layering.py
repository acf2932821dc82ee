"""The import graph of ``analysis``: its subpackages depend one way, and no module imports in a circle.

Every import is read from the source with :mod:`ast`, at module level or inside a function, so a
deferred import counts as much as one at the top. The order of the data flow is
``cycle <- features <- model <- optimise <- report <- pipeline``: a module may import from its own
subpackage and from those before it, never from a later one. ``fea`` never imports ``analysis``.
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
ORDER = ["cycle", "features", "model", "optimise", "report", "pipeline", "study"]


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> set[str]:
    """Every module ``path`` imports (absolute names; ``from a import b`` gives ``a.b`` when that is a module)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
            out.update(f"{node.module}.{alias.name}" for alias in node.names)
    return out


def _graph(package: str) -> dict[str, set[str]]:
    modules = {_module_name(p): p for p in (ROOT / package).rglob("*.py")}
    return {name: {m for m in _imports(path) if m in modules and m != name} for name, path in modules.items()}


def _layer(module: str) -> int | None:
    parts = module.split(".")
    return ORDER.index(parts[1]) if len(parts) > 1 and parts[1] in ORDER else None


def _upward(graph: dict[str, set[str]]) -> list[tuple[str, str]]:
    return sorted((a, b) for a, deps in graph.items() for b in deps
                  if _layer(a) is not None and _layer(b) is not None and _layer(b) > _layer(a))


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import circles of ``graph`` (each as the list of its modules), by depth-first search."""
    found, state = [], {}

    def visit(node, stack):
        state[node] = "open"
        stack.append(node)
        for dep in sorted(graph.get(node, ())):
            if dep in graph and (dep.startswith(node + ".") or node.startswith(dep + ".")):
                continue  # a package and its own modules are one unit
            if state.get(dep) == "open":
                found.append(stack[stack.index(dep):] + [dep])
            elif dep not in state:
                visit(dep, stack)
        stack.pop()
        state[node] = "done"

    for node in sorted(graph):
        if node not in state:
            visit(node, [])
    return found


def test_every_analysis_module_lives_in_a_subpackage_of_the_data_flow():
    top = sorted(p.name for p in (ROOT / "analysis").glob("*.py"))
    assert top == ["__init__.py", "__main__.py"], top
    assert sorted(p.name for p in (ROOT / "analysis").iterdir() if p.is_dir() and p.name != "__pycache__") == \
        sorted(ORDER)


def test_no_subpackage_imports_a_later_one():
    assert _upward(_graph("analysis")) == []


def test_no_module_imports_in_a_circle():
    assert _cycles(_graph("analysis")) == []
    assert _cycles(_graph("fea")) == []


def test_fea_never_imports_analysis():
    offenders = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "fea").rglob("*.py")
                       if any(m.split(".")[0] == "analysis" for m in _imports(p)))
    assert offenders == []


@pytest.mark.parametrize("graph, upward, circles", [
    ({"analysis.cycle.box": {"analysis.model.local"}, "analysis.model.local": set()},
     [("analysis.cycle.box", "analysis.model.local")], []),
    ({"analysis.model.forms": {"analysis.model.local"}, "analysis.model.local": {"analysis.model.forms"}},
     [], [["analysis.model.forms", "analysis.model.local", "analysis.model.forms"]]),
    ({"analysis.report.render": {"analysis.model.io"}, "analysis.model.io": set()}, [], []),
])
def test_the_checks_find_an_upward_import_and_a_circle(graph, upward, circles):
    assert _upward(graph) == upward
    assert _cycles(graph) == circles
