"""config/README.md's key tables are the schema's, as analysis.pipeline.config.docs renders them."""

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from analysis.pipeline.config import load_schema
from analysis.pipeline.config.docs import SECTIONS, config_blocks, describe_range, format_value, update_readme

REPO = Path(__file__).resolve().parents[3]


def test_the_readme_tables_are_the_schemas():
    text = (REPO / "config" / "README.md").read_text()
    overlay = yaml.safe_load((REPO / "config" / "swimmer.yaml").read_text())
    blocks = config_blocks(load_schema(), overlay)
    assert sorted(blocks) == sorted(SECTIONS)
    assert update_readme(text, blocks) == text, "config/README.md is stale: run python -m analysis config-docs"


def test_a_row_shows_default_overlay_range_and_meaning():
    blocks = config_blocks(load_schema(), {"model": {"window_width": 2.0}})
    row = next(line for line in blocks["model"].splitlines() if line.startswith("| `window_width` |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[:4] == ["`window_width`", "`4`", "`2`", "number in [1, 10000]"]
    assert cells[4].startswith("Full width of each window in window spacings")


@pytest.mark.parametrize("node, text", [
    ({"type": "integer", "minimum": 1, "maximum": 1000}, "integer in [1, 1000]"),
    ({"type": ["number", "null"], "exclusiveMinimum": 0, "maximum": 1}, "number in (0, 1]; or null"),
    ({"type": "string", "enum": ["six", "symmetric"]}, "one of `six`, `symmetric`"),
    ({"type": "array", "items": {"type": "number", "minimum": 0}, "minItems": 2, "maxItems": 2},
     "list of 2 numbers, each in [0, inf)"),
    ({"type": "integer", "minimum": 100, "maximum": 10_000_000}, "integer in [100, 1e7]"),
    ({"type": "boolean"}, "true or false"),
])
def test_ranges_in_words(node, text):
    assert describe_range(node, {}) == text


def test_values_in_flow_style():
    assert [format_value(v) for v in (None, True, 0.05, 1e-8, 2**53 - 1, [20.0, 41.0], {"main": {}})] == [
        "null", "true", "0.05", "1e-8", "2^53 - 1", "[20, 41]", "{main: {}}"]


def test_a_page_without_a_block_is_named():
    with pytest.raises(ValueError, match=r"the page's generated blocks \['top'\] are not the schema's"):
        update_readme("<!-- generated: top -->\nold\n<!-- end generated: top -->\n", {"top": "x", "model": "y"})


def test_the_command_checks_and_rewrites_a_stale_page(tmp_path):
    page = tmp_path / "README.md"
    fresh = (REPO / "config" / "README.md").read_text()
    page.write_text(fresh.replace("| `n_windows` | `48` |", "| `n_windows` | `47` |"))
    cmd = [sys.executable, "-m", "analysis", "config-docs", "--readme", str(page),
           "--overlay", str(REPO / "config" / "swimmer.yaml")]
    stale = subprocess.run(cmd + ["--check"], capture_output=True, text=True)
    assert stale.returncode == 1 and "its key tables differ from the schema" in stale.stderr
    assert subprocess.run(cmd, capture_output=True, text=True).returncode == 0
    assert page.read_text() == fresh
