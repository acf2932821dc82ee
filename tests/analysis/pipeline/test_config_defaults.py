"""config/config.yaml, the main job, writes out only schema defaults: the schema's defaults are the main job."""

from pathlib import Path

import yaml

from analysis.pipeline.config import load_schema, resolve_runs

REPO = Path(__file__).resolve().parents[3]


def _leaves(doc, prefix=()):
    for key, value in doc.items():
        if isinstance(value, dict) and value and key != "runs":
            yield from _leaves(value, prefix + (key,))
        else:
            yield prefix + (key,), value


def _default(schema: dict, path: tuple) -> object:
    node = schema
    for key in path:
        node = node["properties"][key]
    return node["default"]


def non_defaults(doc: dict, schema: dict) -> dict:
    """``{dotted key: (value, schema default)}`` for every leaf of ``doc`` that is not its default."""
    return {".".join(p): (v, _default(schema, p)) for p, v in _leaves(doc) if v != _default(schema, p)}


def test_every_key_of_the_main_job_is_its_schema_default():
    doc = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    assert len(dict(_leaves(doc))) >= 10  # the file shows the usual keys, not an empty mapping
    differing = non_defaults(doc, load_schema())
    assert differing == {}, f"config/config.yaml sets non-default values (value, schema default): {differing}"


def test_the_main_job_resolves_to_the_empty_config():
    assert resolve_runs(yaml.safe_load((REPO / "config" / "config.yaml").read_text())) == resolve_runs({})


def test_a_value_off_its_default_is_named():
    doc = {"seed": 20261214, "optimisation": {"shrink_factor": 0.5, "iterations": 4}, "model": {"window_width": 2.0}}
    assert non_defaults(doc, load_schema()) == {"optimisation.shrink_factor": (0.5, 0.65),
                                                "model.window_width": (2.0, 4.0)}
