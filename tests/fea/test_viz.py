import json

import numpy as np
import pytest

from fea.cli import main
from fea.core.record import write_record
from fea.core.schedule import Schedule
from fea.plants.crawler import CrawlerSettings, simulate_crawler
from fea.viz import REGIONS, cycle_frames, region_swelling


@pytest.fixture(scope="module")
def record():
    # two 1 h cycles (cool 50 -> 40 C, heat back) on the coarse mesh
    schedule = Schedule([0.0, 1800.0, 3600.0, 5400.0, 7200.0], [50.0, 40.0, 50.0, 40.0, 50.0],
                        cycle_start_s=[0.0, 3600.0], cycle_params=np.zeros((2, 0)), param_names=())
    settings = CrawlerSettings(element_length_m=2.5e-4, elements_per_layer=2, output_dt_s=300.0)
    return simulate_crawler(schedule, settings).with_key("0" * 64)


def test_region_swelling_is_each_layer_over_its_cured_area(record):
    J = region_swelling(record)
    s = record.settings
    # the two layers of A tile it: their cured-area-weighted J is A's area over its cured area
    cured = {k: s[a] * s[b] for k, (a, b) in REGIONS.items()}
    combined = (J["A_passive"] * cured["A_passive"] + J["A_active"] * cured["A_active"]) / (
        cured["A_passive"] + cured["A_active"])
    np.testing.assert_allclose(combined, record.shape[:, 0] / (s["length_A_m"] * (s["passive_A_m"] + s["active_A_m"])),
                               rtol=2e-3)  # shoelace of the contours against the element-integrated area
    assert J["A_active"].max() > 1.05 and J["A_passive"].max() < J["A_active"].max()  # pNIPAM swells when cold
    np.testing.assert_array_equal(cycle_frames(record), np.flatnonzero(record.time_s >= 3600.0 - 1e-9))
    with pytest.raises(ValueError, match="cycle 5 is not in the record: it has cycles 0 to 1"):
        cycle_frames(record, 5)


def test_figures_and_animation_commands_write_their_files(record, tmp_path):
    from PIL import Image

    path = tmp_path / "R.h5"
    write_record(path, record)
    assert main(["figures", str(path), "--out-dir", str(tmp_path / "figs")]) == 0
    for name in ("snapshots.png", "area_loop.png", "displacement.png", "gait.png"):
        with Image.open(tmp_path / "figs" / name) as image:
            assert image.format == "PNG" and image.size[0] > 300
    assert main(["animate", str(path), "--out", str(tmp_path / "crawler.gif"), "--cycle", "0"]) == 0
    with Image.open(tmp_path / "crawler.gif") as gif:
        assert gif.format == "GIF" and gif.n_frames == len(cycle_frames(record, 0))
    assert main(["animate", str(path), "--out", str(tmp_path / "crawler.avi")]) == 2  # named bad input
    assert not (tmp_path / "crawler.avi").exists()


def test_the_gait_command_prints_and_writes_the_half_cycles(record, tmp_path, capsys):
    path = tmp_path / "R.h5"
    write_record(path, record)
    assert main(["gait", str(path), "--cycle", "0", "--json", str(tmp_path / "gait.json")]) == 0
    printed = capsys.readouterr().out.splitlines()
    assert printed[0].startswith("| half | h | body dx, um | segment |") and len(printed) == 2 + 2 * 3
    doc = json.loads((tmp_path / "gait.json").read_text())
    assert doc["cycle"] == 0 and [h["half"] for h in doc["halves"]] == ["cooling", "heating"]
