import numpy as np
import pytest

from analysis.cycle.box import Box
from analysis.optimise.objective import Objective
from analysis.optimise.slsqp import CycleObjective, OptimisationWarning, optimise_cycle, shrink_box
from analysis.cycle.waveforms import DEFAULT_FULL_RANGES

FULL = Box.from_mapping(DEFAULT_FULL_RANGES, "symmetric")


def test_shrink_is_exact_centred_and_inside():
    rng = np.random.default_rng(0)
    box = FULL
    for _ in range(6):
        centre = box.low + rng.random(4) * box.width
        new = shrink_box(box, centre, 0.65, FULL)
        np.testing.assert_allclose(new.width, 0.65 * box.width, rtol=1e-12)
        new.check_inside(FULL)
        inner = (centre - new.width / 2 >= FULL.low) & (centre + new.width / 2 <= FULL.high)
        np.testing.assert_allclose(new.centre[inner], centre[inner], rtol=1e-12)  # centred when possible
        box = new
    corner = shrink_box(FULL, FULL.low, 0.5, FULL)  # an optimum on the bound: shifted, not squeezed
    np.testing.assert_allclose(corner.low, FULL.low)
    np.testing.assert_allclose(corner.width, 0.5 * FULL.width)


@pytest.mark.parametrize("factor", [0.0, 1.0, 1.5, -0.2, True, "0.5"])
def test_bad_shrink_factor(factor):
    with pytest.raises(ValueError, match=r"shrink factor must be a number in \(0, 1\)"):
        shrink_box(FULL, FULL.centre, factor, FULL)


class QuadraticObjective(CycleObjective):
    """A stand-in for the model: dx is a known concave quadratic of the parameters."""

    def __init__(self, peak, lam=0.0):
        super().__init__(None, Objective(lam, "symmetric"))
        self.peak, self.scale = np.asarray(peak), FULL.width

    def displacement(self, params):
        self.evaluations += len(np.atleast_2d(params))
        z = (np.atleast_2d(params) - self.peak) / self.scale
        return 1.0 - (z**2).sum(1)


def quadratic_objective(peak, lam=0.0):
    return QuadraticObjective(peak, lam)


def test_finds_a_known_interior_optimum():
    peak = np.array([27.0, 58.0, 4.5, 0.4])
    res = optimise_cycle(quadratic_objective(peak), FULL, random_starts=2, seed=1)
    np.testing.assert_allclose(res.x, peak, atol=1e-3 * FULL.width.max())
    assert res.fun == pytest.approx(1.0, abs=1e-6)
    assert len(res.starts) == 3 and all(s.success for s in res.starts)
    assert res.success and res.message.endswith("every start converged")
    assert res.nit == sum(s.nit for s in res.starts) > 0
    assert res.nfev == sum(s.nfev * 9 for s in res.starts) + len(res.starts) + 1  # 2 p + 1 per SLSQP call


def test_respects_the_bounds_and_the_lambda_penalty():
    # peak far outside the box: the optimum sits on the bound; lambda pulls t_cycle to its lower bound
    peak = np.array([10.0, 80.0, 20.0, 2.0])
    box = Box(FULL.names, np.array([22.0, 50.0, 3.0, 0.1]), np.array([30.0, 60.0, 6.0, 0.8]))
    res = optimise_cycle(quadratic_objective(peak), box, random_starts=3, seed=2)
    assert box.contains(res.x[None])[0]
    np.testing.assert_allclose(res.x, [22.0, 60.0, 6.0, 0.8], atol=1e-9)
    penalised = optimise_cycle(quadratic_objective(np.array([26.0, 55.0, 4.5, 0.4]), lam=10.0), box,
                               random_starts=0)
    assert penalised.x[2] == pytest.approx(3.0)
    for s in res.starts:
        assert box.contains(s.x[None])[0]


def test_failed_start_is_warned_and_recorded():
    peak = np.array([27.0, 58.0, 4.5, 0.4])
    with pytest.warns(OptimisationWarning, match=r"SLSQP from the (box centre|halton 0) did not converge: Iteration"):
        res = optimise_cycle(quadratic_objective(peak), FULL, random_starts=1, maxiter=1)
    failed = [s for s in res.starts if not s.success]
    assert [s.label for s in failed] == ["box centre", "halton 0"]
    assert all(s.status == 9 and s.nit == 1 and "Iteration limit" in s.message for s in failed)
    assert not res.success
    assert res.message.endswith("2 did not converge (box centre, halton 0)"), res.message


@pytest.mark.parametrize("lam", [-0.1, "0.1", float("nan"), True])
def test_bad_lambda(lam, fitted_model):
    with pytest.raises(ValueError, match="lambda must be a finite number >= 0"):
        CycleObjective(fitted_model, Objective(lam, "symmetric"))


def test_model_objective_is_deterministic(fitted_model):
    obj = CycleObjective(fitted_model, Objective(0.05, "symmetric"))
    a = optimise_cycle(obj, FULL, random_starts=2, seed=5)
    b = optimise_cycle(CycleObjective(fitted_model, Objective(0.05, "symmetric")), FULL, random_starts=2, seed=5)
    np.testing.assert_array_equal(a.x, b.x)
    assert a.fun == b.fun
    assert a.fun == pytest.approx(a.dx_percent - 0.05 * a.x[2], abs=1e-12)
    # the swimmer's optimum: the coldest and hottest targets with fast ramps
    np.testing.assert_allclose(a.x[[0, 1]], [20.0, 65.0], atol=1e-6)
    assert a.x[3] < 0.1 and 4.0 < a.x[2] < 8.0


def test_parallel_starts_give_the_serial_result(fitted_model):
    """workers=2 runs the starts in processes: the same optimum, starts and evaluation count as one by one
    (bit for bit on this small model; on larger ones only to round-off, see optimisation.parallel_starts)."""
    serial = optimise_cycle(CycleObjective(fitted_model, Objective(0.05, "symmetric")), FULL, random_starts=3,
                            seed=4)
    parallel = optimise_cycle(CycleObjective(fitted_model, Objective(0.05, "symmetric")), FULL, random_starts=3,
                              seed=4, workers=2)
    np.testing.assert_array_equal(parallel.x, serial.x)
    assert parallel.fun == serial.fun and parallel.message == serial.message
    assert parallel.nfev == serial.nfev > 0
    assert [(s.label, s.x.tolist(), s.fun, s.nit) for s in parallel.starts] == \
        [(s.label, s.x.tolist(), s.fun, s.nit) for s in serial.starts]


@pytest.mark.parametrize("workers", [0, 1.5])
def test_bad_workers(workers):
    with pytest.raises(ValueError, match=f"workers must be an integer >= 1, got {workers!r}"):
        optimise_cycle(quadratic_objective(np.array([27.0, 58.0, 4.5, 0.4])), FULL, workers=workers)
