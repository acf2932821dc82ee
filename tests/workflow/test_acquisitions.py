"""Acquisitions in the workflow: each iteration verifies its optimum, then the expected-improvement maximisers one
after the other or (here) in batches, in a trust region around the best verified cycle, and with box_centre:
incumbent the next box is centred on the best verified cycle; with acquisition_sampled_cycles the sampled
simulations' cycles join the process."""

import json
import subprocess
import sys

import numpy as np
import pytest
import yaml

from analysis.cycle.box import Box
from analysis.optimise.slsqp import shrink_box
from analysis.pipeline.config import full_box, load_config_files, resolve_runs
from fea.core.record import read_record

pytestmark = pytest.mark.workflow

SETTINGS = {"optimisation": {"acquisitions": 2, "box_centre": "incumbent", "acquisition_region": "trust_region",
                             "acquisition_batch": 2, "acquisition_sampled_cycles": True}}


@pytest.fixture(scope="module")
def acquired(copy_tiny_run, tmp_path_factory):
    workdir = copy_tiny_run(tmp_path_factory.mktemp("acquire") / "run")
    (workdir / "acquire.yaml").write_text(yaml.safe_dump(SETTINGS))
    out = subprocess.run([sys.executable, "-m", "snakemake", "--workflow-profile", "workflow/profiles/default",
                          "--configfile", "config/test.yaml", "acquire.yaml"], cwd=workdir, capture_output=True,
                         text=True)
    assert out.returncode == 0, out.stderr[-3000:]
    return workdir


def _read(path):
    return json.loads(path.read_text())


def test_each_iteration_verifies_its_acquisitions(acquired):
    run = resolve_runs(load_config_files([acquired / "config/config.yaml", acquired / "config/test.yaml",
                                          acquired / "acquire.yaml"]))["main"]
    cycles = run["sampling"]["warmup_cycles"] + run["optimisation"]["verify_cycles"]
    for k, before in ((0, 2), (1, 5)):  # iteration 0: optimum and centre; then iteration 0's 4 and optimum 1
        it = acquired / "results/main" / f"iter{k}"
        verify = _read(it / "verify.json")
        box = Box.from_json(it / "box.json")
        assert len(verify["acquisitions"]) == 2
        for j, a in enumerate(verify["acquisitions"]):
            proposal = _read(it / "acquisitions" / f"acq0{j}.json")
            assert proposal["points"] <= before + j and proposal["expected_improvement"] >= 0
            x = np.array([a["params"][n] for n in box.names])
            assert np.all((x >= box.low - 1e-12) & (x <= box.high + 1e-12))
            assert x.tolist() == proposal["x"]
            # the simulated record repeats that cycle warm-up + verify_cycles times
            record = read_record(it / "records" / f"acq0{j}.h5")
            assert record.cycle_start_s.shape[0] == cycles
            assert np.isfinite(a["F_verified"])


def test_the_sampled_cycles_in_the_box_join_every_process(acquired):
    from analysis.features.extract import read_features

    for k in (0, 1):
        it = acquired / "results/main" / f"iter{k}"
        box = Box.from_json(it / "box.json")
        inside = 0
        for j in range(k + 1):
            for path in sorted((acquired / "results/main" / f"iter{j}" / "features").glob("t*.h5")):
                f = read_features(path)
                x = f.cycle_params[f.warmup_cycles:]
                inside += int(np.all((x >= box.low - 1e-9) & (x <= box.high + 1e-9), axis=1).sum())
        assert inside > 0
        for j in (0, 1):
            proposal = _read(it / "acquisitions" / f"acq0{j}.json")
            assert proposal["sampled"] == inside
            assert proposal.get("sampled_noise") is None or proposal["sampled_noise"] > 0


def test_the_next_box_is_centred_on_the_incumbent(acquired):
    run = resolve_runs(load_config_files([acquired / "config/config.yaml", acquired / "config/test.yaml",
                                          acquired / "acquire.yaml"]))["main"]
    it0 = acquired / "results/main/iter0"
    verify, box0 = _read(it0 / "verify.json"), Box.from_json(it0 / "box.json")
    candidates = [(verify["optimum"]["F_verified"], [verify["optimum"]["params"][n] for n in box0.names]),
                  (verify["centre"]["F_verified"], box0.centre.tolist())]
    candidates += [(a["F_verified"], [a["params"][n] for n in box0.names]) for a in verify["acquisitions"]]
    best = max(candidates, key=lambda c: c[0])[1]
    expected = shrink_box(box0, np.array(best), run["optimisation"]["shrink_factor"], full_box(run["waveform"]))
    box1 = Box.from_json(acquired / "results/main/iter1/box.json")
    assert box1.low == pytest.approx(expected.low, abs=1e-9) and box1.high == pytest.approx(expected.high, abs=1e-9)


def test_iteration_0_proposes_one_batch_within_its_first_trust_region(acquired):
    # optimum and centre, then one batch of 2: the edge stays at its initial 0.8 of the box (under 3
    # successes, under 4 failures), and with under p + 2 points the region is a cube around the incumbent
    it0 = acquired / "results/main/iter0"
    verify, box = _read(it0 / "verify.json"), Box.from_json(it0 / "box.json")
    seen = [(verify["optimum"]["F_verified"], [verify["optimum"]["params"][n] for n in box.names]),
            (verify["centre"]["F_verified"], box.centre.tolist())]
    incumbent = (np.array(max(seen, key=lambda c: c[0])[1]) - box.low) / box.width
    first, second = (_read(it0 / "acquisitions" / f"acq0{j}.json") for j in (0, 1))
    for proposal in (first, second):
        assert proposal["trust_length"] == 0.8 and proposal["points"] == 2
        z = (np.array(proposal["x"]) - box.low) / box.width
        assert np.all(np.abs(z - incumbent) <= 0.4 + 1e-9), (z, incumbent)
    # the second sees the first at its believed F, not its verified one, and goes elsewhere
    assert "believed" not in first and second["believed"] == 1
    assert np.max(np.abs(np.array(second["x"]) - np.array(first["x"])) / box.width) > 0.01
    assert [a["F_mean"] for a in verify["acquisitions"]] == [first["F_mean"], second["F_mean"]]
