"""The typed result files: each round-trips through its JSON, names a missing key, and checks its format."""

import json

import pytest

from analysis.report.results import (
    Acquisition,
    Gate,
    IterationMetrics,
    MeasuredCycle,
    Optimum,
    ResultFormatError,
    SampledCycles,
    Verification,
    VerifiedAcquisition,
    VerifiedCentre,
    VerifiedOptimum,
)

SAMPLED = SampledCycles(best_params=[30.0, 55.0, 5.0, 0.5], best_F=0.32, best_dx_percent=0.6, mean_dx_percent=0.2,
                        mean_F=0.1, cycles=90)
OPTIMUM = Optimum(names=["T_low", "T_high", "t_cycle", "eta_ramp"], x=[20.0, 65.0, 5.96, 0.03125], F_pred=0.47,
                  dx_pred_percent=0.77, t_cycle_h=5.96, lambda_percent_per_h=0.05, parameterisation="symmetric",
                  centre_F_pred=-0.09, sampled=SAMPLED, success=True, message="ok", nfev=40, nit=9, starts=[],
                  wall_time_s=1.5)
MEASURED = MeasuredCycle(dx_verified_percent=0.8, dx_verified_per_cycle=[0.79, 0.81], F_verified=0.5, t_cycle_h=5.96)


def test_the_optimum_round_trips_and_derives_its_params(tmp_path):
    doc = OPTIMUM.to_json()
    assert doc["format"] == "gelcrawl-optimum/1" and doc["params"] == {"T_low": 20.0, "T_high": 65.0,
                                                                       "t_cycle": 5.96, "eta_ramp": 0.03125}
    assert "trust_region" not in doc and doc["sampled"]["best_F"] == 0.32
    OPTIMUM.write(tmp_path / "optimum.json")
    assert Optimum.read(tmp_path / "optimum.json") == OPTIMUM
    assert Optimum.from_json(json.loads(json.dumps({**doc, "trust_region": {"radius": 1.0}}))).trust_region == {
        "radius": 1.0}


def test_a_verified_optimum_carries_its_relative_error():
    o = VerifiedOptimum.of(OPTIMUM, MEASURED)
    assert o.dx_rel_error == pytest.approx(abs(0.77 / 0.8 - 1)) and o.params == OPTIMUM.params and o.F_verified == 0.5
    still = MeasuredCycle(dx_verified_percent=0.0, dx_verified_per_cycle=[0.0], F_verified=-0.3, t_cycle_h=5.96)
    assert VerifiedOptimum.of(OPTIMUM, still).dx_rel_error is None
    v = Verification(o, VerifiedCentre.of(-0.09, MEASURED))
    doc = v.to_json()
    assert set(doc) == {"format", "optimum", "centre", "acquisitions"} and doc["centre"]["F_pred"] == -0.09
    assert Verification.from_json(doc) == v and v.best_F == 0.5
    assert "centre" not in Verification(o).to_json() and Verification.from_json(Verification(o).to_json()).centre is None


def test_metrics_leave_out_what_the_fit_did_not_record():
    scores = {"gamma_r_dot": 0.9, "gamma_xi": 0.8, "gamma_xi_measured_r_dot": 0.85, "test_samples": 300,
              "test_cycles": 10, "free_run": {"rel_error": 0.04}, "per_phase": {}}
    m = IterationMetrics.of(scores, train_simulations=10, train_sims=["iter0/train00"], train_cycles=100,
                            model_params={}, online_gamma_r_dot=0.7, online_gamma_xi=0.6)
    doc = m.to_json()
    assert "fit_time_s" not in doc and "alpha_actuator" not in doc and doc["online_gamma_xi"] == 0.6
    assert IterationMetrics.from_json(doc) == m and m.free_run_dx_rel_error == 0.04


def test_a_wrong_format_or_missing_key_is_named():
    doc = OPTIMUM.to_json()
    with pytest.raises(ResultFormatError, match=r"optimum.json: format 'gelcrawl-optimum/0', expected "
                                                r"'gelcrawl-optimum/1'"):
        Optimum.from_json({**doc, "format": "gelcrawl-optimum/0"}, "optimum.json")
    del doc["sampled"]["cycles"]
    with pytest.raises(ResultFormatError, match=r"optimum.json.sampled: no key 'cycles'"):
        Optimum.from_json(doc, "optimum.json")
    with pytest.raises(ResultFormatError, match=r"verify.json: format None"):
        Verification.from_json({"optimum": {}}, "verify.json")


def test_the_gate_opens_on_both_gammas_after_the_fewest_cycles():
    gate = Gate(threshold=0.5, min_cycles=3, planned=["train00", "train01", "train02", "train03"])
    assert not gate.record("train00", 2, 0.9, 0.9)  # both Gammas pass, but only 2 of the 3 cycles
    assert not gate.record("train01", 2, 0.6, 0.4)  # 4 cycles, the locomotion model's Gamma is below
    assert gate.record("train02", 2, 0.6, 0.55) and gate.stopped_early and gate.cycles == 6
    assert Gate.from_json(gate.to_json()) == gate and gate.to_json()["format"] == "gelcrawl-gate/1"
    never = Gate(threshold=None, min_cycles=1, planned=["train00"])
    assert not never.record("train00", 5, 1.0, 1.0) and not never.stopped_early


def test_a_verification_reads_its_acquisitions_back_as_records():
    proposal = Acquisition(names=["T_low", "T_high"], x=[21.0, 64.0], expected_improvement=0.01, F_mean=0.6,
                           F_sd=0.05, F_prior=0.55, best_F=0.5, prior="model", points=2, kernel="k", wall_time_s=1.0)
    better = MeasuredCycle(dx_verified_percent=0.9, dx_verified_per_cycle=[0.9], F_verified=0.62, t_cycle_h=5.0)
    a = VerifiedAcquisition.of(proposal, better)
    assert a.params == {"T_low": 21.0, "T_high": 64.0} and a.F_mean == 0.6 and a.F_verified == 0.62
    v = Verification(VerifiedOptimum.of(OPTIMUM, MEASURED), None, [a])
    back = Verification.from_json(json.loads(json.dumps(v.to_json())))
    assert back == v and isinstance(back.acquisitions[0], VerifiedAcquisition) and back.best_F == 0.62
    with pytest.raises(ResultFormatError, match=r"acquisitions\[0\]: no key 'F_sd'"):
        doc = v.to_json()
        del doc["acquisitions"][0]["F_sd"]
        Verification.from_json(doc, "verify.json")
    with pytest.raises(ResultFormatError, match="format 'gelcrawl-verification/1', expected 'gelcrawl-verification/2'"):
        Verification.from_json({**v.to_json(), "format": "gelcrawl-verification/1"})
