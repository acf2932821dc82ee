"""The key tables of ``config/README.md``, generated from the schema (plant sections and limits included).

The schema is the one table of every config key: its type, range, default and meaning. This module
renders it as Markdown, one block per section between ``<!-- generated: NAME -->`` and
``<!-- end generated: NAME -->`` markers, and :func:`update_readme` replaces those blocks in the page.
``python -m analysis config-docs --write config/README.md`` regenerates the page's tables;
``tests/analysis/pipeline/test_config_docs.py`` fails when they differ from the schema.
"""

from __future__ import annotations

import re
from collections.abc import Mapping

from analysis.pipeline.config.schema import resolve_ref

__all__ = ["SECTIONS", "config_blocks", "describe_range", "format_value", "update_readme"]

#: The sections rendered as tables, in page order (``top`` is every key that is not a section).
SECTIONS = ("top", "defs", "waveform", "sampling", "features", "model", "optimisation", "fine_check", "limits", "swimmer",
            "hydrogel", "crawler")
_BLOCK = re.compile(r"<!-- generated: (\w+) -->\n.*?<!-- end generated: \1 -->", re.S)


def _number(value: float | int) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        digits = str(abs(value))
        if abs(value) >= 10**6 and len(digits.rstrip("0")) == 1:  # 1e7, not 10000000
            return f"{'-' if value < 0 else ''}{digits[0]}e{len(digits) - 1}"
        return "2^53 - 1" if value == 2**53 - 1 else str(value)
    if value.is_integer() and abs(value) < 1e6:
        return str(int(value))
    if value != 0 and not 1e-3 <= abs(value) < 1e6:
        mantissa, exponent = f"{value:e}".split("e")
        return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"
    return repr(value)


def format_value(value: object) -> str:
    """A config value in YAML flow style: ``null``, ``true``, ``0.05``, ``[20, 41]``, ``{main: {}}``."""
    if value is None:
        return "null"
    if isinstance(value, (bool, int, float)):
        return _number(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k}: {format_value(v)}" for k, v in value.items()) + "}"
    return str(value)


def _interval(node: dict) -> str:
    low = node.get("exclusiveMinimum", node.get("minimum"))
    high = node.get("exclusiveMaximum", node.get("maximum"))
    if low is None and high is None:
        return ""
    left = "(" if "exclusiveMinimum" in node or low is None else "["
    right = ")" if "exclusiveMaximum" in node or high is None else "]"
    return f" in {left}{'-inf' if low is None else _number(low)}, {'inf' if high is None else _number(high)}{right}"


def describe_range(node: dict, root: dict) -> str:
    """What a schema node allows, in words: ``integer in [1, 1000]``, ``one of `a`, `b```, ``... ; or null``."""
    node = resolve_ref(node, root)
    if "enum" in node:
        return "one of " + ", ".join(f"`{format_value(v)}`" for v in node["enum"])
    kinds = node.get("type")
    kinds = list(kinds) if isinstance(kinds, list) else [kinds]
    parts = [_describe_kind(kind, node, root) for kind in kinds if kind != "null"]
    return "; ".join(parts) + ("; or null" if "null" in kinds else "")


def _describe_kind(kind: str | None, node: dict, root: dict) -> str:
    if kind in ("integer", "number"):
        return kind + _interval(node)
    if kind == "boolean":
        return "true or false"
    if kind == "string":
        return "text"
    if kind == "object" or kind is None and "properties" in node:
        return "mapping"
    if kind == "array":
        items = resolve_ref(node.get("items", {}), root)
        noun = {"integer": "integers", "number": "numbers", "string": "strings"}.get(items.get("type"), "values")
        low, high = node.get("minItems"), node.get("maxItems")
        count = (f"{low} " if low is not None and low == high else
                 f"at least {low} " if low is not None else "")
        each = _interval(items)
        return f"list of {count}{noun}" + (f", each{each}" if each else "")
    return "any value"


def _meaning(node: dict) -> str:
    text = " ".join(str(node.get("description", "")).split())
    text = re.sub(r"see \$defs/\w+", "see the range rules above", text)
    text = re.sub(r"; (in [\[(][^;]*[\])]|one of [^;]*)$", "", text)  # the range column says it
    return text.replace("|", "\\|")


def _rows(section: Mapping, root: dict, overlay: Mapping, prefix: str = "") -> list[str]:
    rows = []
    for key, raw in section.get("properties", {}).items():
        node = resolve_ref(raw, root)
        name = f"{prefix}{key}"
        nested = node.get("properties", {})
        if node.get("type") == "object" and nested and all("default" in resolve_ref(v, root) for v in nested.values()):
            rows.append(f"| `{name}` | | | mapping | {_meaning(node)} (rows below) |")
            rows += _rows(node, root, overlay.get(key, {}) if isinstance(overlay, Mapping) else {}, f"{name}.")
            continue
        default = f"`{format_value(node['default'])}`" if "default" in node else ""
        changed = f"`{format_value(overlay[key])}`" if isinstance(overlay, Mapping) and key in overlay else ""
        rows.append(f"| `{name}` | {default} | {changed} | {describe_range(node, root)} | {_meaning(node)} |")
    return rows


def _table(description: str, rows: list[str], overlay_name: str) -> str:
    head = [f"| key | default | {overlay_name} | range | meaning |", "|---|---|---|---|---|"]
    return "\n".join(([description, ""] if description else []) + head + rows)


def config_blocks(schema: dict, overlay: Mapping, overlay_name: str = "config/swimmer.yaml") -> dict[str, str]:
    """The Markdown of every generated block of ``config/README.md``.

    Parameters
    ----------
    schema : dict
        The full schema (:func:`analysis.pipeline.config.load_schema`).
    overlay : mapping
        A config overlay whose values get a column of their own (the swimmer job's ``config/swimmer.yaml``).
    overlay_name : str
        That column's title.

    Returns
    -------
    dict
        ``{name: text}`` for every name of :data:`SECTIONS`, without the markers.
    """
    props = schema["properties"]
    sections = {k for k, v in props.items() if v.get("type") == "object" and v.get("properties")}
    top = {"properties": {k: v for k, v in props.items() if k not in sections}}
    blocks = {"top": _table("", _rows(top, schema, overlay), overlay_name),
              "defs": "\n".join(f"- `{name}`: {_meaning(node)}" for name, node in schema.get("$defs", {}).items())}
    for name in SECTIONS[2:]:
        node = props[name]
        blocks[name] = _table(_meaning(node), _rows(node, schema, overlay.get(name, {})), overlay_name)
    return blocks


def update_readme(text: str, blocks: Mapping[str, str]) -> str:
    """``text`` with the content of each ``<!-- generated: NAME -->`` block replaced by ``blocks[NAME]``.

    Raises
    ------
    ValueError
        If the page lacks a block of ``blocks`` or holds one that ``blocks`` does not.
    """
    found = _BLOCK.findall(text)
    if sorted(found) != sorted(blocks):
        raise ValueError(f"the page's generated blocks {sorted(found)} are not the schema's {sorted(blocks)}")
    return _BLOCK.sub(lambda m: f"<!-- generated: {m.group(1)} -->\n{blocks[m.group(1)]}\n"
                                f"<!-- end generated: {m.group(1)} -->", text)
