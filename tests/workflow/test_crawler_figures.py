"""The crawler_figures step: the pictures of a run's final answer, read from its verification record."""

import numpy as np
import pytest
from PIL import Image

from analysis.pipeline.steps.plots import CRAWLER_FIGURES, write_crawler_figures
from analysis.report.summary import RunSummary
from fea.core.record import write_record
from fea.core.schedule import Schedule
from fea.plants.crawler import CrawlerSettings, simulate_crawler

pytestmark = [pytest.mark.workflow, pytest.mark.xdist_group("tiny_run")]  # the session's tiny run


def test_the_final_answers_record_is_drawn_and_a_missing_one_is_named(tiny_run_once, tmp_path):
    summary = tiny_run_once[0] / "results/main/summary.json"
    final = RunSummary.read(summary).final
    out = {name: str(tmp_path / "plots" / f"{name}.png") for name in CRAWLER_FIGURES}
    out["crawler_animation"] = str(tmp_path / "plots" / "crawler_animation.gif")
    # the tiny swimmer run's summary, with a coarse crawler record standing in for its final answer's
    schedule = Schedule([0.0, 1800.0, 3600.0, 5400.0, 7200.0], [50.0, 40.0, 50.0, 40.0, 50.0],
                        cycle_start_s=[0.0, 3600.0], cycle_params=np.zeros((2, 0)), param_names=())
    record = simulate_crawler(schedule, CrawlerSettings(element_length_m=2.5e-4, elements_per_layer=2,
                                                        output_dt_s=600.0))
    path = tmp_path / f"iter{final.iteration}" / "records" / f"{final.source}.h5"
    path.parent.mkdir(parents=True)
    write_record(path, record.with_key("0" * 64))
    other = tmp_path / f"iter{final.iteration}" / "records" / "acq99.h5"
    with pytest.raises(FileNotFoundError, match=f"no record {final.source}.h5 of iteration {final.iteration} "
                                                r"\(the run's final answer\) among the 1 verification records"):
        write_crawler_figures(str(summary), [str(other)], out)
    write_crawler_figures(str(summary), [str(other), str(path)], out)
    for name in CRAWLER_FIGURES:
        with Image.open(out[name]) as image:
            assert image.format == "PNG" and image.size[0] > 300
    with Image.open(out["crawler_animation"]) as gif:
        assert gif.format == "GIF" and gif.n_frames > 1
    with pytest.raises(ValueError, match=r"missing \['crawler_gait'\]"):
        write_crawler_figures(str(summary), [str(path)], {k: v for k, v in out.items() if k != "crawler_gait"})
