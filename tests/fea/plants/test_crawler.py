import numpy as np
import pytest

from fea.core.errors import SettingsError
from fea.core.schedule import Schedule
from fea.fem.material import T_CURE_K
from fea.fem.mesh import polygon_area
from fea.plants.crawler import CrawlerSettings, simulate_crawler
from fea.plants.registry import get_plant

COARSE = {"element_length_m": 2.5e-4, "elements_per_layer": 2, "output_dt_s": 600.0}


@pytest.fixture(scope="module")
def short_run():
    # a 5 K cooling in 30 min and a 30 min hold: the bilayers start to swell and bend
    schedule = Schedule([0.0, 1800.0, 3600.0], [50.0, 45.0, 45.0])
    return simulate_crawler(schedule, CrawlerSettings(**COARSE))


def test_crawler_record_has_segment_areas_pose_and_contours(short_run):
    rec = short_run
    g = CrawlerSettings(**COARSE)
    assert rec.plant == "crawler" and rec.shape_names == ("area_A_m2", "area_B_m2")
    assert rec.body_length_m == pytest.approx(g.body_length_m)
    # drained at 50 C, 0.15 K above T_cure: within 0.1 % of the cured areas
    np.testing.assert_allclose(rec.shape[0], [g.length_A_m * g.thickness_A_m, g.length_B_m * g.thickness_B_m],
                               rtol=1e-3)
    assert np.all(rec.shape[-1] > rec.shape[0] * 1.005)  # cooling swells the pNIPAM layers
    for k, name in enumerate(("A", "B")):  # each contour's shoelace area against the element-integrated area
        shoelace = np.array([polygon_area(c) for c in rec.contours[name]])
        np.testing.assert_allclose(shoelace, rec.shape[:, k], rtol=2e-3)
    assert set(rec.contours) == {"A", "linker", "B", "A_passive", "A_active", "B_passive", "B_active"}
    for seg in ("A", "B"):  # the two layers tile their bilayer
        layers = [np.array([polygon_area(c) for c in rec.contours[f"{seg}_{k}"]]) for k in ("passive", "active")]
        np.testing.assert_allclose(layers[0] + layers[1], [polygon_area(c) for c in rec.contours[seg]], rtol=1e-12)
        assert np.all(layers[1][-1] / layers[1][0] > layers[0][-1] / layers[0][0])  # pNIPAM swells more
    assert rec.pose.shape == (len(rec.time_s), 3) and abs(rec.pose[0, 2]) < 1e-2  # rad: nearly as cured (A, B differ)
    # it rests on the floor: the body's lowest point is within nanometres of y = 0, and it touches
    lowest = min(float(c[:, :, 1].min()) for c in rec.contours.values())
    # the penalty lets a loaded corner sink by nanometres: 28 nm with the default 5 contact points per edge,
    # whose end points carry 1/10 of the edge (8 nm with 3 points, 1/3 each)
    assert abs(lowest) < 5e-8
    assert min(rec.solver_stats["contact_length_m"]) > 0
    # quasi-static vertical balance: the floor carries the weight less buoyancy, Delta rho g A_cured, per width
    weight = 100.0 * 9.81 * (g.length_A_m * g.thickness_A_m + g.length_B_m * g.thickness_B_m
                             + g.linker_length_m * g.linker_thickness_m)
    # at every step, to Newton's force tolerance (1e-8 G L per node, 2e-4 of the weight summed over the nodes)
    np.testing.assert_allclose(rec.solver_stats["floor_normal_force_N_per_m"], weight, rtol=1e-3)


def test_the_orientation_is_zero_in_the_cured_state():
    # drained at the cure temperature without weight, the body is its cured shape (U = 0 to the solver's
    # tolerance): the B -> A line of the area centroids is the cured one, theta = 0 to round-off
    cured = Schedule([0.0, 600.0], [T_CURE_K - 273.15] * 2)
    weightless = simulate_crawler(cured, CrawlerSettings(**COARSE, net_density_kg_m3=1e-9))
    assert abs(weightless.pose[0, 2]) < 1e-12
    # its weight sags it by a fraction of a micrometre: a tilt of tens of nanoradians (it was -16.9 mrad
    # when the cured axis came from unweighted quadrature points and the pose from area centroids)
    resting = simulate_crawler(cured, CrawlerSettings(**COARSE))
    assert abs(resting.pose[0, 2]) < 1e-6


def test_the_floor_statistics_per_segment_add_up_to_the_whole_floor(short_run):
    stats = short_run.solver_stats
    force = np.array(stats["segment_normal_force_N_per_m"])  # (outputs, segments A, linker, B)
    length = np.array(stats["segment_contact_length_m"])
    assert force.shape == length.shape == (len(short_run.time_s), 3)
    np.testing.assert_allclose(force.sum(axis=1), stats["floor_normal_force_N_per_m"], rtol=1e-12)
    np.testing.assert_allclose(length.sum(axis=1), stats["contact_length_m"], rtol=1e-12)
    assert np.all(length[:, 1] == 0) and np.all(force[:, 1] == 0)  # the linker hangs between the bilayers
    # both bilayers rest on the floor at the start; as they curl on cooling, B (the smaller) lifts off and A
    # carries the whole weight
    assert np.all(force[0, [0, 2]] > 0) and np.all(force[:, 0] > 0)
    assert force[-1, 2] == 0 and force[-1, 0] == pytest.approx(stats["floor_normal_force_N_per_m"][-1], rel=1e-12)
    sliding = np.array(stats["segment_sliding_fraction"])
    np.testing.assert_allclose((sliding * length).sum(axis=1),
                               np.array(stats["sliding_fraction"]) * stats["contact_length_m"], rtol=1e-10, atol=1e-15)


def test_crawler_is_a_plant_with_named_setting_errors():
    plant = get_plant("crawler")
    assert plant.settings_from_mapping({"friction_coefficient": 0.2}).friction_coefficient == 0.2
    with pytest.raises(SettingsError, match=r"unknown crawler setting\(s\) \['friction'\]"):
        plant.settings_from_mapping({"friction": 0.2})
    with pytest.raises(SettingsError, match=r"crawler setting 'mixing' = 'smooth'; expected one of"):
        plant.settings_from_mapping({"mixing": "smooth"})
    with pytest.raises(SettingsError, match=r"'linker_height_m' = 0\.0: the linker must be suspended"):
        CrawlerSettings(linker_height_m=0.0)
    with pytest.raises(SettingsError, match=r"'contact_points_per_edge' = 4; expected one of \[3, 5, 7, 9\]"):
        plant.settings_from_mapping({"contact_points_per_edge": 4})
    schema = plant.config_section()["properties"]
    assert schema["friction_coefficient"]["default"] == 0.1 and "linker_height_m" in schema


def test_the_config_schema_imports_the_plants_without_scipy():
    # every snakemake start generates the schema from the plants' settings: keep that import light
    import subprocess
    import sys

    code = ("import sys; from fea.plants.registry import PLANTS; [p.config_section() for p in PLANTS.values()]; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('scipy', 'numba')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def _three_short_cycles() -> Schedule:
    # three 1 h cycles (cool 50 -> 40 C in 30 min, heat back in 30 min) with their cycle metadata
    times, temps = [0.0], [50.0]
    for k in range(3):
        times += [3600.0 * k + 1800.0, 3600.0 * (k + 1)]
        temps += [40.0, 50.0]
    return Schedule(times, temps, cycle_start_s=[0.0, 3600.0, 7200.0], cycle_params=np.zeros((3, 0)),
                    param_names=())


def test_a_killed_crawler_run_resumes_from_its_checkpoint_and_gives_the_same_record(tmp_path, monkeypatch, caplog):
    import logging

    import fea.plants.crawler as crawler

    schedule, settings = _three_short_cycles(), CrawlerSettings(**COARSE)
    whole = simulate_crawler(schedule, settings, checkpoint=tmp_path / "whole.ckpt")
    assert (tmp_path / "whole.ckpt").exists()  # the caller removes it once the record is stored

    saved = []
    real_save = crawler.save_checkpoint

    def save_then_die(path, fingerprint, state):  # the job is killed right after its second checkpoint
        real_save(path, fingerprint, state)
        saved.append(state["t_s"])
        if len(saved) == 2:
            raise KeyboardInterrupt("killed")

    monkeypatch.setattr(crawler, "save_checkpoint", save_then_die)
    with pytest.raises(KeyboardInterrupt):
        simulate_crawler(schedule, settings, checkpoint=tmp_path / "run.ckpt")
    assert saved == [3600.0, 7200.0]
    monkeypatch.setattr(crawler, "save_checkpoint", real_save)
    with caplog.at_level(logging.INFO, logger="fea.plants.crawler"):
        resumed = simulate_crawler(schedule, settings, checkpoint=tmp_path / "run.ckpt")
    assert "resuming from the checkpoint at t = 2.00 h (cycle 3 of 3)" in caplog.text
    assert "all 3 cycles done" in caplog.text  # the progress line of the last cycle
    for field in ("time_s", "shape", "pose", "temperature_C"):
        np.testing.assert_array_equal(getattr(resumed, field), getattr(whole, field))
    for name in whole.contours:
        np.testing.assert_array_equal(resumed.contours[name], whole.contours[name])
    for key in ("steps", "newton_iterations", "factorisations", "contact_length_m", "sliding_fraction",
                "floor_normal_force_N_per_m"):
        assert resumed.solver_stats[key] == whole.solver_stats[key], key
    # a checkpoint of another simulation is ignored (and said so), never used
    other = CrawlerSettings(**{**COARSE, "friction_coefficient": 0.2})
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="fea.core.checkpoint"):
        crawler.load_checkpoint(tmp_path / "run.ckpt", crawler.simulation_fingerprint(
            "crawler", other.to_mapping(), schedule))
    assert "belongs to another simulation" in caplog.text


@pytest.fixture(scope="module")
def one_cycle_moves():
    # a compressed nominal cycle (3 h ramp to 25 C, 1 h hold, 3 h ramp to 55 C, 1 h hold) on the coarse mesh
    schedule = Schedule([0.0, 3 * 3600.0, 4 * 3600.0, 7 * 3600.0, 8 * 3600.0], [50.0, 25.0, 25.0, 55.0, 55.0])
    base = CrawlerSettings(**COARSE)
    mirrored = CrawlerSettings(**{**COARSE, "length_A_m": base.length_B_m, "length_B_m": base.length_A_m,
                                  "active_A_m": base.active_B_m, "active_B_m": base.active_A_m,
                                  "passive_A_m": base.passive_B_m, "passive_B_m": base.passive_A_m})
    symmetric = CrawlerSettings(**{**COARSE, "length_B_m": base.length_A_m, "active_B_m": base.active_A_m,
                                   "passive_B_m": base.passive_A_m})
    return {name: float(np.diff(simulate_crawler(schedule, s).pose[[0, -1], 0])[0])
            for name, s in (("base", base), ("mirrored", mirrored), ("symmetric", symmetric))}


def test_the_mirrored_crawler_moves_the_same_amount_the_other_way(one_cycle_moves):
    base, mirrored = one_cycle_moves["base"], one_cycle_moves["mirrored"]
    assert base > 1e-6  # it moves (micrometres a cycle) towards A, the larger bilayer, which lies at +x ...
    assert mirrored == pytest.approx(-base, rel=0.02)  # ... and its mirror image moves back


def test_a_symmetric_crawler_does_not_move(one_cycle_moves):
    assert abs(one_cycle_moves["symmetric"]) < 0.02 * abs(one_cycle_moves["base"])
