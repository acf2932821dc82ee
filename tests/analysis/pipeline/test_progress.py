"""The one console line per optimisation iteration (analysis.pipeline.steps.verify.progress_line)."""

import json

from analysis.pipeline.steps.verify import progress_line
from analysis.report.results import Verification, VerifiedOptimum


def _verification(path, F):
    path.parent.mkdir(parents=True, exist_ok=True)
    Verification(VerifiedOptimum(dx_verified_percent=0.5, dx_verified_per_cycle=[0.5], F_verified=F, t_cycle_h=5.0,
                                 params={"T_low": 30.0}, dx_pred_percent=0.5, F_pred=F, dx_rel_error=0.0)).write(path)
    return str(path)


def _write(path, doc):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc))
    return str(path)


def test_progress_line_counts_hits_and_names_the_best_iteration(tmp_path):
    notes = [_write(tmp_path / f"iter{k}/records/{s}.json", {"cache_hit": hit})
             for k, s, hit in [(0, "train00", True), (0, "optimum", False), (1, "train00", True)]]
    verify = [_verification(tmp_path / f"iter{k}/verify.json", F) for k, F in [(0, 0.31), (1, 0.4667)]]
    assert progress_line("main", 1, 4, notes, verify, 53) == (
        "run main iteration 2/4: 3/53 simulations done (2 cache hits), best verified F 0.4667 (iteration 1)")
    # a worse later iteration keeps the earlier best
    verify.append(_verification(tmp_path / "iter2/verify.json", -1.0))
    assert progress_line("main", 2, 4, notes, verify, 53).endswith("best verified F 0.4667 (iteration 1)")
