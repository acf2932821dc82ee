"""Imports sit at the top of each module; an import inside a function says why on its line ("deferred:").

The reasons are import costs (docs/design.md, section 10, measured with ``python -X importtime``) or an
import cycle; anything else belongs at the top, where it shows the module's dependencies.
"""

import ast
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def deferred_imports(source: str) -> list[tuple[int, str]]:
    """``(line, text)`` of every import inside a function of ``source`` without a ``deferred:`` comment."""
    lines = source.splitlines()
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for sub in ast.walk(node):
                if isinstance(sub, (ast.Import, ast.ImportFrom)) and "# deferred:" not in lines[sub.lineno - 1]:
                    found.append((sub.lineno, lines[sub.lineno - 1].strip()))
    return found


def test_every_function_level_import_says_why():
    files = sorted(p for d in ("analysis", "fea") for p in (REPO / d).rglob("*.py"))
    assert len(files) > 60
    offending = [f"{p.relative_to(REPO)}:{n}: {text}" for p in files for n, text in deferred_imports(p.read_text())]
    assert offending == [], "\n".join(offending)


def test_an_unexplained_import_is_found():
    source = "import os\n\ndef f():\n    import json\n    import sys  # deferred: why\n    return json, sys\n"
    assert deferred_imports(source) == [(4, "import json")]
