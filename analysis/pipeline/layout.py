"""The results layout of a run: every path the loop writes, which simulations an iteration runs, and their options.

One run's folder (``results/{run}/``; its logs under ``logs/{run}/``)::

    plant_settings.yaml                   the plant's settings, read by every simulation
    iter{k}/box.json                      the iteration's search box
    iter{k}/samples.json                  the sampling plan (every sampled simulation's cycles)
    iter{k}/schedules/{sim}.json          each simulation's temperature schedule
    iter{k}/records/{sim}.h5, {sim}.json  its record (a copy of the cache entry) and provenance note
    iter{k}/features/{sim}.h5             its features
    iter{k}/model.h5, metrics.json        the chained model and its test scores
    iter{k}/gate.json                     adaptive runs only: the training simulations streamed, and the gate
    iter{k}/optimum.json, verify.json     the model's optimum and its periodic verification
    iter{k}/acquisitions/{sim}.json       each acquisition's proposal (the expected-improvement maximiser)
    summary.json, summary.md, summary.html, plots/{name}.png

``{sim}`` is ``train00, train01, ..., test00, ...`` for the sampled simulations (:func:`sampled_sims`)
and ``optimum`` (and at iteration 0 ``centre``) for the verification runs (:func:`verification_sims`), then
``acq00, acq01, ...`` for the acquisitions (:func:`acquisition_sims`; :func:`checked_sims` lists both).
The Snakemake rules take their patterns from ``RunLayout()`` (wildcards ``{run}``, ``{iter}``, ``{sim}``),
the step functions and the studies take real paths from ``RunLayout.of(name, results=folder)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from analysis.cycle.plan import simulation_ids
from analysis.report.results import Gate

__all__ = ["RunLayout", "sweep_summary", "report_front", "verification_sims", "acquisition_sims", "batch_start",
           "checked_sims",
           "is_periodic", "sampled_sims", "training_sims", "test_sims", "is_adaptive",
           "feature_options", "limit_options", "simulation_cycles", "trained_sims"]


@dataclass(frozen=True)
class RunLayout:
    """Paths of one run's results and logs.

    Parameters
    ----------
    root : str
        The run's results folder; ``"results/{run}"`` (the default) gives Snakemake patterns.
    logs : str
        The run's log folder.

    Every method takes an iteration ``k`` and (where it applies) a simulation id ``sim``; pass
    ``"{iter}"`` and ``"{sim}"`` (the defaults) to get a pattern.
    """

    root: str = "results/{run}"
    logs: str = "logs/{run}"

    @classmethod
    def of(cls, run: str, results: str | Path = "results", logs: str | Path = "logs") -> RunLayout:
        """The layout of run ``run`` under the folders ``results`` and ``logs``."""
        return cls(f"{Path(results).as_posix()}/{run}", f"{Path(logs).as_posix()}/{run}")

    # run-level files
    @property
    def plant_settings(self) -> str:
        return f"{self.root}/plant_settings.yaml"

    def summary(self, ext: str = "json") -> str:
        """``summary.json``, ``summary.md`` or ``summary.html``."""
        return f"{self.root}/summary.{ext}"

    def plot(self, name: str = "{plot}", ext: str = "png") -> str:
        """A figure, ``plots/{name}.png`` (or ``.gif`` for an animation)."""
        return f"{self.root}/plots/{name}.{ext}"

    # iteration files
    def iteration(self, k: int | str = "{iter}") -> str:
        return f"{self.root}/iter{k}"

    def box(self, k: int | str = "{iter}") -> str:
        return f"{self.iteration(k)}/box.json"

    def samples(self, k: int | str = "{iter}") -> str:
        return f"{self.iteration(k)}/samples.json"

    def model(self, k: int | str = "{iter}") -> str:
        return f"{self.iteration(k)}/model.h5"

    def metrics(self, k: int | str = "{iter}") -> str:
        return f"{self.iteration(k)}/metrics.json"

    def gate(self, k: int | str = "{iter}") -> str:
        return f"{self.iteration(k)}/gate.json"

    def optimum(self, k: int | str = "{iter}") -> str:
        return f"{self.iteration(k)}/optimum.json"

    def acquisition(self, k: int | str = "{iter}", sim: str = "{sim}") -> str:
        """An acquisition's proposal: where the expected improvement is highest, and the GP's view there."""
        return f"{self.iteration(k)}/acquisitions/{sim}.json"

    def verify(self, k: int | str = "{iter}") -> str:
        return f"{self.iteration(k)}/verify.json"

    # simulation files
    def schedule(self, k: int | str = "{iter}", sim: str = "{sim}") -> str:
        return f"{self.iteration(k)}/schedules/{sim}.json"

    def record(self, k: int | str = "{iter}", sim: str = "{sim}") -> str:
        return f"{self.iteration(k)}/records/{sim}.h5"

    def note(self, k: int | str = "{iter}", sim: str = "{sim}") -> str:
        """The simulation's provenance note (cache key, cache hit, wall time)."""
        return f"{self.iteration(k)}/records/{sim}.json"

    def features(self, k: int | str = "{iter}", sim: str = "{sim}") -> str:
        return f"{self.iteration(k)}/features/{sim}.h5"

    # the fine check of the run's answer (optional: fine_check.levels)
    def fine_settings(self, level: int | str = "{level}") -> str:
        """The plant settings of fine-check level ``level`` (1, 2, ...: the run's, with the level's merged on)."""
        return f"{self.root}/fine_check/level{level}/plant_settings.yaml"

    @property
    def fine_choice(self) -> str:
        """Which cycle the fine check re-simulates as the run's answer: iteration, source, params."""
        return f"{self.root}/fine_check/choice.json"

    @property
    def fine_check(self) -> str:
        return f"{self.root}/fine_check/fine_check.json"

    def fine_file(self, kind: str, sim: str = "{sim}") -> str:
        """A fine-check file: ``schedules/{final,centre}.json``, or a simulation's ``records/{sim}.h5`` (and
        its ``.json`` note) or ``features/{sim}.h5``, ``sim`` being ``final_L<level>`` or ``centre_L<level>``."""
        ext = {"schedules": "json", "records": "h5", "notes": "json", "features": "h5"}[kind]
        folder = "records" if kind == "notes" else kind
        return f"{self.root}/fine_check/{folder}/{sim}.{ext}"

    def log(self, name: str, k: int | str | None = "{iter}") -> str:
        """A step's log: ``logs/{run}/iter{k}/{name}.log``, or ``logs/{run}/{name}.log`` with ``k=None``."""
        return f"{self.logs}/{name}.log" if k is None else f"{self.logs}/iter{k}/{name}.log"


def sweep_summary(ext: str = "json", results: str | Path = "results") -> str:
    """The sweep summary over every run (``sweep_summary.json``, ``.md`` or ``.html``)."""
    return f"{Path(results).as_posix()}/sweep_summary.{ext}"


def report_front(results: str | Path = "results") -> str:
    """The report's first page (reStructuredText): each run's final optimum."""
    return f"{Path(results).as_posix()}/report.rst"


def verification_sims(k: int | str) -> list[str]:
    """The verification runs of iteration ``k``: its optimum, and at ``k = 0`` the box centre too."""
    return ["optimum", "centre"] if int(k) == 0 else ["optimum"]


def acquisition_sims(run: dict) -> list[str]:
    """The acquisitions of every iteration, in the order they run: ``acq00, acq01, ...``
    (``optimisation.acquisitions`` of them)."""
    return [f"acq{j:02d}" for j in range(run["optimisation"]["acquisitions"])]


def batch_start(run: dict, j: int) -> int:
    """The first acquisition of acquisition ``j``'s batch (``optimisation.acquisition_batch`` per batch): the
    batch's proposals see the verified runs before it, and each the proposals of the batch before it."""
    q = run["optimisation"]["acquisition_batch"]
    return j - j % q


def checked_sims(run: dict, k: int | str) -> list[str]:
    """Every periodic verification run of iteration ``k``: :func:`verification_sims`, then the acquisitions."""
    return verification_sims(k) + acquisition_sims(run)


def is_periodic(sim: str) -> bool:
    """Whether ``sim`` is a periodic verification run (optimum, centre or acquisition), not a sampled one."""
    return sim in ("optimum", "centre") or sim.startswith("acq")


def sampled_sims(sampling: dict) -> list[str]:
    """The sampled simulations of every iteration, training then test (the config's ``sampling`` section)."""
    return simulation_ids(sampling["train_simulations"], sampling["test_simulations"])


def training_sims(sampling: dict) -> list[str]:
    """The planned training simulations of an iteration, in plan order."""
    return [s for s in sampled_sims(sampling) if s.startswith("train")]


def test_sims(sampling: dict) -> list[str]:
    """The held-out test simulations of an iteration."""
    return [s for s in sampled_sims(sampling) if s.startswith("test")]


test_sims.__test__ = False  # a layout function, not a test for pytest to collect


def is_adaptive(run: dict) -> bool:
    """Whether the run carries one adaptive model across iterations (``model.estimator: rls``)."""
    return run["model"]["estimator"] == "rls"


def feature_options(run: dict) -> dict:
    """The feature-extraction options of a resolved run (:func:`analysis.features.extract.extract_features`)."""
    f = run["features"]
    return {"warmup_cycles": run["sampling"]["warmup_cycles"], "cutoff_harmonics": f["cutoff_harmonics"],
            "filter_order": f["filter_order"], "phase": f["phase"], "phaser_order": f["phaser_order"]}


def limit_options(run: dict) -> dict:
    """The run's resource limits (its ``limits:`` section) as :func:`simulation_job` keywords."""
    return {"max_dofs": run["limits"]["max_dofs"], "max_memory_gib": run["limits"]["max_memory_gib"]}


def simulation_cycles(run: dict, sim: str) -> int:
    """Cycles simulated by ``sim``, warm-up included: a sampled simulation's or a verification run's."""
    s = run["sampling"]
    per_run = run["optimisation"]["verify_cycles"] if is_periodic(sim) else s["cycles_per_simulation"]
    return int(s["warmup_cycles"] + per_run)


def trained_sims(run: dict, layout: RunLayout, k: int) -> list[str]:
    """The training simulations iteration ``k`` simulated: the whole plan, or an adaptive run's streamed ones.

    For an adaptive run this reads ``gate.json`` (the Gamma gate may stop the stream before the plan's end),
    so the iteration's fit must have run.
    """
    if is_adaptive(run):
        return list(Gate.read(layout.gate(k)).simulated)
    return training_sims(run["sampling"])
