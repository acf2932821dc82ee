"""Resource estimates from the settings alone (fea/core/resources.py): mesh counts, the memory model, the limits."""

import dataclasses
import json
import logging
import math
import typing
from pathlib import Path

import numpy as np
import pytest

import fea.plants.crawler_geometry
import fea.plants.hydrogel
from fea.cli import main as fea_main
from fea.core.errors import SettingsError
from fea.core.resources import (DEFAULT_MAX_DOFS, DEFAULT_MAX_MEMORY_GIB, MEMORY_MODEL, ResourceEstimate,
                                ResourceLimits, block_grid_size, check_estimate, fe_peak_memory_gib)
from fea.core.schedule import Schedule
from fea.fem.mesh import boundary_loop_of, layered_rectangle
from fea.plants.crawler import CrawlerSettings
from fea.plants.crawler_geometry import ACTIVE, PASSIVE, crawler_mesh, crawler_mesh_size
from fea.plants.hydrogel import HydrogelSettings, build_problem, hydrogel_mesh_size
from fea.plants.registry import get_plant

REPO = Path(__file__).resolve().parents[3]


def _random_mapping(cls, rng, skip=()):
    """A mapping drawn from the whole box of the settings dataclass ``cls``: numbers and counts log-uniform
    (uniform when the range reaches 0 or below), strings among their choices."""
    hints = typing.get_type_hints(cls)
    out = {}
    for f in dataclasses.fields(cls):
        meta, hint = f.metadata, hints[f.name]
        if f.name in skip:
            continue
        if hint is str:
            out[f.name] = str(rng.choice(meta["choices"]))
        elif hint is int and meta["low"] <= 0:  # a count that may be 0 (a refinement level): uniform
            out[f.name] = int(rng.integers(meta["low"], meta["high"] + 1))
        elif hint is int:  # log-uniform too: small counts as often as large ones
            out[f.name] = min(int(np.exp(rng.uniform(np.log(meta["low"]), np.log(meta["high"] + 1)))), meta["high"])
        elif hint is float:
            low, high = meta["low"], meta["high"]
            out[f.name] = float(np.exp(rng.uniform(np.log(low), np.log(high)))) if low > 0 else \
                float(rng.uniform(low, high))
    return out


def _accepted(cls, rng, size_of, count, max_dofs, tries=20000, **fixed):
    """``count`` settings from the whole box whose estimate stays at or under ``max_dofs`` (cheap to mesh)."""
    found = []
    for _ in range(tries):
        try:
            settings = cls.from_mapping({**_random_mapping(cls, rng, skip=fixed), **fixed})
        except SettingsError:
            continue  # e.g. a linker that does not fit within the bilayers
        if size_of(settings).dofs(True) <= max_dofs:
            found.append(settings)
            if len(found) == count:
                return found
    raise AssertionError(f"only {len(found)} of {count} settings found in {tries} draws")


def _crawler_loops(mesh):
    loops = [boundary_loop_of(mesh, np.flatnonzero(mesh.segment == k)) for k in range(3)]
    loops += [boundary_loop_of(mesh, np.flatnonzero((mesh.segment == k) & (mesh.layer == tag)))
              for k in (0, 2) for tag in (PASSIVE, ACTIVE)]
    return sum(len(loop) for loop in loops)


def test_crawler_counts_equal_the_real_mesh_for_random_geometries_from_the_whole_box():
    rng = np.random.default_rng(20261221)
    for settings in _accepted(CrawlerSettings, rng, crawler_mesh_size, count=6, max_dofs=30_000):
        size = crawler_mesh_size(settings)
        mesh = crawler_mesh(settings)  # the independent reference: the mesh itself
        real_dofs = 2 * mesh.n_nodes + mesh.n_vertices + (settings.kinematics == "generalised_plane_strain")
        estimate = get_plant("crawler").estimate_resources(settings.to_mapping(), 100)
        assert estimate.dofs == real_dofs, settings  # exact, so well within a factor 2
        assert (size.elements, size.nodes, size.vertices) == (len(mesh.elements), mesh.n_nodes, mesh.n_vertices)
        assert size.contour_nodes == _crawler_loops(mesh)
        xs, ys = np.unique(mesh.nodes[:, 0]).size, np.unique(mesh.nodes[:, 1]).size
        assert size.lines_across == min(xs, ys)


def test_hydrogel_counts_equal_the_real_problem_for_random_settings_from_the_whole_box():
    rng = np.random.default_rng(7)
    for problem in ("free_block", "substrate_layer", "bilayer"):
        for settings in _accepted(HydrogelSettings, rng, hydrogel_mesh_size, count=3, max_dofs=30_000,
                                  problem=problem):
            size = hydrogel_mesh_size(settings)
            thick = [settings.passive_thickness_m, settings.active_thickness_m] if problem == "bilayer" else \
                [settings.active_thickness_m]
            ny = [settings.ny_passive, settings.ny_active] if problem == "bilayer" else [settings.ny_active]
            mesh = layered_rectangle(settings.length_m, thick, settings.nx, ny)
            stretch = problem != "substrate_layer" and settings.kinematics == "generalised_plane_strain"
            estimate = get_plant("hydrogel").estimate_resources(settings.to_mapping(), 10)
            assert estimate.dofs == 2 * mesh.n_nodes + mesh.n_vertices + stretch
            assert size.elements == len(mesh.elements)
            assert size.contour_nodes == len(fea.plants.hydrogel.boundary_loop(mesh))


def test_the_default_meshes_match_the_discretised_problems():
    from fea.fem.assembly import discretise

    settings = CrawlerSettings()
    mesh = crawler_mesh(settings)
    disc = discretise(mesh, settings.layers(), kinematics=settings.kinematics, mixing=settings.mixing)
    assert get_plant("crawler").estimate_resources({}, 3).dofs == disc.n_dof == 1242
    problem = build_problem(HydrogelSettings(problem="bilayer"))
    assert get_plant("hydrogel").estimate_resources({"problem": "bilayer"}, 3).dofs == problem.disc.n_dof == 1276


def test_block_grid_size_of_an_l_shaped_body():
    # two blocks of 2 x 1 and 1 x 1 elements side by side, the second only in the lower row
    active = np.array([[True, True], [True, False]])
    size = block_grid_size([2, 1], [1, 3], active, regions=[active])
    # Q2 node lines: x 0..6 (7), y 0..8 (9); the missing block (x lines 5, 6 and y lines 3..8) drops 2 x 6 nodes
    assert size.elements == 2 * 1 + 1 * 1 + 2 * 3
    assert size.nodes == 7 * 9 - 2 * 6
    assert size.vertices == 4 * 5 - 1 * 3
    assert size.contour_nodes == 2 * (3 + 1 + 1 + 3 + 2 + 4)  # two nodes per element edge around the L
    with pytest.raises(ValueError, match=r"active has shape \(2, 2\); expected \(2, 3\)"):
        block_grid_size([1, 1, 1], [1, 1], active)


def test_the_shipped_memory_model_lies_above_every_measurement():
    data = json.loads((REPO / "docs" / "memory_model.json").read_text())
    fe = [row for row in data["rows"] if row["plant"] != "swimmer"]
    assert len(fe) >= 10
    for row in fe:
        model = fe_peak_memory_gib(row["elements"], row["dof"], row["lines_across"], row["output_points"],
                                   row["contour_nodes"])
        assert row["peak_rss_gib"] < model < 1.6 * row["peak_rss_gib"] + 0.1, row["case"]
        estimate = get_plant(row["plant"]).estimate_resources({**row["settings"], "output_dt_s": 30.0},
                                                              row["output_points"])
        assert estimate.dofs == row["dof"]
    # every accepted setting stays under 2 GiB: the largest measurement the default limits accept
    accepted = [row["peak_rss_gib"] for row in data["rows"] if row["default_limits_pass"]]
    assert max(accepted) < 2.0


def test_memory_grows_with_each_term():
    base = fe_peak_memory_gib(100, 1000, 10, 10, 100)
    assert base == pytest.approx(MEMORY_MODEL["base_gib"] + 100 * MEMORY_MODEL["gib_per_element"]
                                 + 1000 * 10 * MEMORY_MODEL["gib_per_dof_line"]
                                 + 10 * 100 * MEMORY_MODEL["gib_per_contour_point"])
    for args in ((200, 1000, 10, 10, 100), (100, 2000, 10, 10, 100), (100, 1000, 20, 10, 100),
                 (100, 1000, 10, 20, 100), (100, 1000, 10, 10, 200)):
        assert fe_peak_memory_gib(*args) > base


@pytest.mark.parametrize("kwargs, message", [
    ({"max_dofs": 50}, r"limits.max_dofs = 50; expected an integer in \[100, 10000000\]"),
    ({"max_dofs": 2.0e4}, r"limits.max_dofs = 20000.0; expected an integer"),
    ({"max_dofs": True}, r"limits.max_dofs = True; expected an integer"),
    ({"max_memory_gib": 0.1}, r"limits.max_memory_gib = 0.1; expected a number of GiB in \[0.25, 256\]"),
    ({"max_memory_gib": math.inf}, r"limits.max_memory_gib = inf; expected a number of GiB"),
    ({"max_memory_gib": "2"}, r"limits.max_memory_gib = '2'; expected a number of GiB"),
])
def test_limits_out_of_range_name_the_key(kwargs, message):
    with pytest.raises(SettingsError, match=message):
        ResourceLimits(**kwargs)
    with pytest.raises(SettingsError, match=r"unknown limit\(s\) \['max_cpu'\]"):
        ResourceLimits.from_mapping({"max_cpu": 1})
    assert ResourceLimits.from_mapping(None) == ResourceLimits(DEFAULT_MAX_DOFS, DEFAULT_MAX_MEMORY_GIB)


def test_check_estimate_names_the_settings_the_estimate_and_each_limit_exceeded():
    estimate = ResourceEstimate("crawler", 30_000, 1.0, "'element_length_m' = 1e-05")
    check_estimate(estimate, ResourceLimits(max_dofs=30_000))  # at the limit passes
    check_estimate(None, ResourceLimits(max_dofs=100))  # a plant without an estimate passes
    with pytest.raises(SettingsError) as info:
        check_estimate(estimate, ResourceLimits(max_dofs=29_999, max_memory_gib=0.5, names=("--max-dofs", "--mem")))
    message = str(info.value)
    assert "crawler settings 'element_length_m' = 1e-05 give an estimated 30,000 DOF and 1 GiB" in message
    assert "over --max-dofs = 29,999 and --mem = 0.5 GiB" in message
    with pytest.raises(SettingsError, match=r"over limits.max_memory_gib = 0.5 GiB; coarsen"):
        check_estimate(estimate, ResourceLimits(max_dofs=30_000, max_memory_gib=0.5))


@pytest.fixture
def no_meshing(monkeypatch):
    """Any mesh building fails the test: an estimate must come from the settings alone."""
    def refuse(*args, **kwargs):
        raise AssertionError("a mesh was built")

    monkeypatch.setattr(fea.plants.crawler_geometry, "block_mesh", refuse)
    monkeypatch.setattr(fea.plants.hydrogel, "layered_rectangle", refuse)


@pytest.mark.parametrize("plant, settings, keys, dofs", [
    ("crawler", {"element_length_m": 1e-9}, "'element_length_m' = 1e-09, 'elements_per_layer' = 1",
     "119,800,044 DOF"),
    ("crawler", {"elements_per_layer": 64}, "'element_length_m' = 0.0001, 'elements_per_layer' = 64", "41,191 DOF"),
    ("hydrogel", {"nx": 4096}, "'nx' = 4096, 'ny_active' = 4", "167,960 DOF"),
])
def test_simulate_rejects_a_huge_mesh_before_meshing_with_exit_2(tmp_path, no_meshing, caplog, plant, settings,
                                                                 keys, dofs):
    import yaml

    (tmp_path / "S.yaml").write_text(yaml.safe_dump(settings))
    schedule = Schedule(np.array([0.0, 3600.0]), np.array([50.0, 30.0]))
    (tmp_path / "W.json").write_text(json.dumps(schedule.to_json_dict()))
    args = ["simulate", "--plant", plant, "--settings", str(tmp_path / "S.yaml"), "--schedule",
            str(tmp_path / "W.json"), "--out", str(tmp_path / "R.h5"), "--cache", str(tmp_path / "cache")]
    with caplog.at_level(logging.ERROR, logger="fea"):
        assert fea_main(args) == 2
    errors = [r.getMessage() for r in caplog.records if r.levelno >= logging.ERROR]
    assert len(errors) == 1 and "\n" not in errors[0]
    assert keys in errors[0] and f"give an estimated {dofs}" in errors[0]
    assert f"over --max-dofs = {DEFAULT_MAX_DOFS:,}" in errors[0]
    assert not (tmp_path / "R.h5").exists() and not list(tmp_path.glob("cache/**/*.h5"))


def test_simulate_takes_its_limits_from_the_command_line(tmp_path, caplog):
    (tmp_path / "S.yaml").write_text("problem: free_block\nnx: 4\nny_active: 2\n")
    schedule = Schedule(np.array([0.0, 600.0]), np.array([50.0, 49.0]))
    (tmp_path / "W.json").write_text(json.dumps(schedule.to_json_dict()))
    args = ["simulate", "--plant", "hydrogel", "--settings", str(tmp_path / "S.yaml"), "--schedule",
            str(tmp_path / "W.json"), "--out", str(tmp_path / "R.h5")]
    dofs = get_plant("hydrogel").estimate_resources({"nx": 4, "ny_active": 2}, 7).dofs
    assert dofs == 2 * 9 * 5 + 5 * 3 + 1
    with caplog.at_level(logging.ERROR, logger="fea"):
        assert fea_main([*args, "--max-dofs", "100"]) == 2  # the eight-element block needs more
    assert f"give an estimated {dofs} DOF" in caplog.text and "over --max-dofs = 100" in caplog.text
    caplog.clear()
    with caplog.at_level(logging.ERROR, logger="fea"):
        assert fea_main([*args, "--max-memory-gib", "0.1"]) == 2
    assert "--max-memory-gib = 0.1; expected a number of GiB in [0.25, 256]" in caplog.text
    assert fea_main([*args, "--max-dofs", str(dofs)]) == 0  # at the limit: simulated
    assert (tmp_path / "R.h5").exists()
