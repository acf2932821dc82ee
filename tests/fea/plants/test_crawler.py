import numpy as np
import pytest

from fea.core.errors import SettingsError
from fea.core.schedule import Schedule
from fea.fem.mesh import polygon_area
from fea.plants.crawler import CrawlerSettings, simulate_crawler
from fea.plants.registry import get_plant

COARSE = {"element_length_m": 2.5e-4, "elements_per_layer": 1, "output_dt_s": 600.0}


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
    assert set(rec.contours) == {"A", "linker", "B"}
    assert rec.pose.shape == (len(rec.time_s), 3) and abs(rec.pose[0, 2]) < 1e-3  # rad: nearly as cured
    # it rests on the floor: the body's lowest point is within a nanometre of y = 0, and it touches
    lowest = min(float(c[:, :, 1].min()) for c in rec.contours.values())
    assert abs(lowest) < 1e-8  # the penalty lets a loaded corner sink by nanometres
    assert min(rec.solver_stats["contact_length_m"]) > 0
    # quasi-static vertical balance: the floor carries the weight less buoyancy, Delta rho g A_cured, per width
    weight = 100.0 * 9.81 * (g.length_A_m * g.thickness_A_m + g.length_B_m * g.thickness_B_m
                             + g.linker_length_m * g.linker_thickness_m)
    # at every step, to Newton's force tolerance (1e-8 G L per node, 2e-4 of the weight summed over the nodes)
    np.testing.assert_allclose(rec.solver_stats["floor_normal_force_N_per_m"], weight, rtol=1e-3)


def test_crawler_is_a_plant_with_named_setting_errors():
    plant = get_plant("crawler")
    assert plant.settings_from_mapping({"friction_coefficient": 0.2}).friction_coefficient == 0.2
    with pytest.raises(SettingsError, match=r"unknown crawler setting\(s\) \['friction'\]"):
        plant.settings_from_mapping({"friction": 0.2})
    with pytest.raises(SettingsError, match=r"crawler setting 'mixing' = 'smooth'; expected one of"):
        plant.settings_from_mapping({"mixing": "smooth"})
    with pytest.raises(SettingsError, match=r"'linker_height_m' = 0\.0: the linker must be suspended"):
        CrawlerSettings(linker_height_m=0.0)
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
