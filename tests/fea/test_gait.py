import dataclasses

import numpy as np
import pytest

from fea.core.schedule import Schedule
from fea.gait import SEGMENT_NAMES, gait_table, half_cycle_gait, segment_contact, temperature_trend
from fea.plants.crawler import CrawlerSettings, simulate_crawler
from fea.viz import cycle_frames


@pytest.fixture(scope="module")
def record():
    # two 2 h cycles on the coarse mesh: cool 50 -> 35 C in 30 min, hold, heat back in 30 min, hold
    t = [0.0]
    T = [50.0]
    for start in (0.0, 7200.0):
        t += [start + 1800.0, start + 3600.0, start + 5400.0, start + 7200.0]
        T += [35.0, 35.0, 50.0, 50.0]
    schedule = Schedule(t, T, cycle_start_s=[0.0, 7200.0], cycle_params=np.zeros((2, 0)), param_names=())
    settings = CrawlerSettings(element_length_m=2.5e-4, elements_per_layer=2, output_dt_s=300.0)
    return simulate_crawler(schedule, settings)


def test_the_temperature_trend_holds_the_last_ramps_sign():
    T = np.array([50.0, 40.0, 30.0, 30.0, 30.0, 45.0, 55.0, 55.0, 50.0])
    np.testing.assert_array_equal(temperature_trend(T), [-1, -1, -1, -1, -1, 1, 1, 1, -1])
    np.testing.assert_array_equal(temperature_trend([30.0, 30.0, 40.0]), [1, 1, 1])  # a leading hold: the first ramp's
    np.testing.assert_array_equal(temperature_trend([30.0, 30.0]), [-1, -1])


def test_the_half_cycles_partition_the_cycle(record):
    frames = cycle_frames(record)
    halves = half_cycle_gait(record, frames)
    assert [h["half"] for h in halves] == ["cooling", "heating"]
    assert [h["duration_h"] for h in halves] == pytest.approx([1.0, 1.0], abs=1e-9)  # ramp + hold each
    # the halves' moves add up to the cycle's (a sum over the same intervals, split in two)
    cycle_dx = 1e6 * (record.pose[frames[-1], 0] - record.pose[frames[0], 0])
    assert sum(h["dx_um"] for h in halves) == pytest.approx(cycle_dx, rel=1e-12, abs=1e-12)
    for h in halves:
        assert sum(s["weight_share"] for s in h["segments"].values()) == pytest.approx(1.0, rel=1e-12)
        assert h["segments"]["linker"] == {"touching": 0.0, "weight_share": 0.0, "sliding_while_touching": 0.0,
                                           "max_contact_um": 0.0}  # it hangs between the bilayers
        assert h["segments"]["A"]["touching"] == 1.0  # the larger bilayer never leaves the floor
    table = gait_table(halves).splitlines()
    assert len(table) == 2 + 2 * len(SEGMENT_NAMES) and table[2].startswith("| cooling | 1.00 |")


def test_the_contact_state_comes_from_the_per_segment_statistics(record):
    contact = segment_contact(record)
    stats = record.solver_stats
    np.testing.assert_allclose(contact.weight_share.sum(axis=1), 1.0, rtol=1e-12)
    np.testing.assert_allclose(contact.contact_length_m.sum(axis=1), stats["contact_length_m"], rtol=1e-12)
    assert contact.touching.shape == (len(record.time_s), 3) and not contact.touching[:, 1].any()


def test_records_without_the_statistics_and_bad_frames_are_named(record):
    stats = {k: v for k, v in record.solver_stats.items() if k != "segment_sliding_fraction"}
    older = dataclasses.replace(record, solver_stats=stats)
    with pytest.raises(ValueError, match=r"without \['segment_sliding_fraction'\] \(records of crawler revision 8"):
        segment_contact(older)
    with pytest.raises(ValueError, match="frames must be at least 2 consecutive output indices; got 2 from"):
        half_cycle_gait(record, np.array([0, 2]))
