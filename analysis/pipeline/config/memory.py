"""Peak memory of a run's model jobs (the fit and the chained predictions), estimated from its config alone.

The simulations are bounded by :mod:`fea.core.resources`; the model jobs grow with the config
too, and without a check a config the schema accepts could ask the fit for millions of samples
or the optimiser for millions of integration steps. Both are linear in their size, with
coefficients measured with :mod:`tracemalloc` on the crawler's and the swimmer's features and
models at the main jobs' model settings (``python -m benchmarks.perf.model_job_memory``, docs/fea.md, "Memory"):

``fit``
    1,370-1,570 B per training or test sample at ``window_width`` 2-4 (20k to 206k samples),
    1,920-2,210 B at 16 (a sample is stored once and visited window by window):
    ``1460 + 55 window_width`` bytes per sample.
``prediction``
    1,104 B per RK4 step and candidate on the swimmer's model, 712 B on the crawler's (the shape,
    its affine step maps, the body velocity and the pose of every step are held at once). The optimiser evaluates ``2 p + 1`` candidates
    per call (the point and a central difference per parameter), each of
    ``prediction_cycles x steps_per_cycle`` steps; the metrics predict every test
    simulation's cycles, one candidate.

Each coefficient is raised by a quarter, as the simulation model's are, and a base of 0.25 GiB
(the process with NumPy, SciPy and scikit-learn) is added.
"""

from __future__ import annotations

from analysis.cycle.waveforms import parameter_names

__all__ = ["FIT_BYTES_PER_SAMPLE", "FIT_BYTES_PER_SAMPLE_AND_WIDTH", "PREDICTION_BYTES_PER_STEP", "BASE_GIB",
           "MARGIN", "model_job_memory_gib"]

FIT_BYTES_PER_SAMPLE = 1460.0
FIT_BYTES_PER_SAMPLE_AND_WIDTH = 55.0
PREDICTION_BYTES_PER_STEP = 1104.0
BASE_GIB = 0.25
MARGIN = 1.25
_GIB = 1024.0 ** 3


def model_job_memory_gib(run: dict, samples_per_cycle: float) -> dict[str, tuple[float, str]]:
    """Estimated peak memory of the fit and of the optimiser's predictions, GiB, with what sets each.

    Parameters
    ----------
    run : dict
        A validated run config (``sampling``, ``model``, ``optimisation``, ``waveform``).
    samples_per_cycle : float
        Output samples in the longest cycle of the full ranges (its duration over the plant's
        ``output_dt_s``).

    Returns
    -------
    dict
        ``{"fit": (GiB, explanation), "prediction": (GiB, explanation)}``.
    """
    sampling, model, opt = run["sampling"], run["model"], run["optimisation"]
    pooled = opt["iterations"] if model["pool_iterations"] else 1
    cycles = sampling["warmup_cycles"] + sampling["cycles_per_simulation"]
    sims = sampling["train_simulations"] * pooled + sampling["test_simulations"]
    samples = sims * cycles * samples_per_cycle
    per_sample = FIT_BYTES_PER_SAMPLE + FIT_BYTES_PER_SAMPLE_AND_WIDTH * model["window_width"]
    fit = BASE_GIB + MARGIN * samples * per_sample / _GIB
    candidates = 2 * len(parameter_names(run["waveform"]["parameterisation"])) + 1
    steps = model["steps_per_cycle"] * max(candidates * opt["prediction_cycles"], cycles)
    prediction = BASE_GIB + MARGIN * steps * PREDICTION_BYTES_PER_STEP / _GIB
    return {
        "fit": (fit, f"{sims:g} simulations (sampling.train_simulations x {pooled} pooled iterations + "
                     f"sampling.test_simulations) x {cycles} cycles x {samples_per_cycle:.4g} samples per cycle = "
                     f"{samples:.4g} samples"),
        "prediction": (prediction, f"model.steps_per_cycle = {model['steps_per_cycle']} x max({candidates} "
                                   f"candidates x optimisation.prediction_cycles = {opt['prediction_cycles']}, "
                                   f"{cycles} cycles of a test simulation) = {steps:.4g} steps"),
    }
