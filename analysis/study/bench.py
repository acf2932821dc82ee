"""One study setting: the resolved run config, its output folder and the simulation cache every method shares."""

from __future__ import annotations

import copy
import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

from analysis.cycle.box import Box
from analysis.optimise.objective import Objective
from analysis.pipeline.config import full_box, load_config_files, resolve_runs
from analysis.pipeline.steps.simulate import write_plant_settings
from analysis.pipeline.workdir import REPO
from fea.plants.registry import PLANTS

__all__ = ["Bench", "BudgetExhausted", "RLS_MODEL_KEYS", "GATE_KEYS", "loop_settings", "load_bench"]

RLS_MODEL_KEYS = ("estimator", "lambda_rls", "lambda_gamma", "initial_covariance", "rebase", "rls_samples_per_cycle")
"""The ``model`` keys that only the adaptive estimator reads (and ``estimator`` itself)."""
GATE_KEYS = ("stop_at_gamma", "gate_min_cycles")
"""The ``sampling`` keys that only the Gamma gate reads."""


class BudgetExhausted(RuntimeError):
    """A method asked for a simulation its remaining budget of cycles cannot pay for."""


def loop_settings(run: dict) -> dict:
    """The sections of a resolved run config that the loop's results depend on, for a study's key.

    The plant and its settings, ``waveform``, ``sampling``, ``features``, ``model`` and ``optimisation``
    (not the seed, the run's name, the cache or other plants' sections), without the keys that do not
    act: :data:`RLS_MODEL_KEYS` when ``model.estimator`` is batch, :data:`GATE_KEYS` when
    ``sampling.stop_at_gamma`` is null. So adding an adaptive-only setting does not invalidate stored
    batch results.
    """
    out = {k: copy.deepcopy(run[k]) for k in ("plant", run["plant"], "waveform", "sampling", "features", "model",
                                              "optimisation")}
    if out["model"]["estimator"] == "batch":
        for k in RLS_MODEL_KEYS:
            out["model"].pop(k)
    if out["sampling"]["stop_at_gamma"] is None:
        for k in GATE_KEYS:
            out["sampling"].pop(k)
    return out


@dataclass(frozen=True)
class Bench:
    """One study setting.

    Parameters
    ----------
    config : dict
        The merged config (config files, plant, cache) from which ``run`` is resolved; the loop passes
        it to Snakemake.
    run : dict
        The resolved run config (:func:`analysis.pipeline.config.resolve_runs`); a task replaces its seed.
    out : Path
        Output folder of this plant (traces, ``true_optimum.json``, ``results.json``).
    cache : Path
        The simulation cache every method shares.
    """

    config: dict
    run: dict
    out: Path
    cache: Path

    @property
    def plant(self) -> str:
        return self.run["plant"]

    @property
    def objective(self) -> Objective:
        return Objective.from_config(self.run)

    @property
    def box(self) -> Box:
        """The full box: the peers' search space and the loop's iteration-0 box."""
        return full_box(self.run["waveform"])

    @property
    def warmup(self) -> int:
        return int(self.run["sampling"]["warmup_cycles"])

    @property
    def verify_cycles(self) -> int:
        return int(self.run["optimisation"]["verify_cycles"])

    @property
    def eval_cycles(self) -> int:
        """Cycles of one periodic verification run: the warm-up and ``verify_cycles``."""
        return self.warmup + self.verify_cycles

    @property
    def settings_path(self) -> Path:
        return self.out / "plant_settings.yaml"

    def measure_key(self) -> str:
        """SHA-256 of what a periodic verification's ``F`` depends on: the plant and its settings, the
        waveform, the features, the warm-up and verification cycles and the objective (not the loop's
        settings): the true optimum ``F*`` of one setting holds for every loop variant on it."""
        r = self.run
        doc = {"plant": r["plant"], "settings": r[r["plant"]], "waveform": r["waveform"], "features": r["features"],
               "warmup_cycles": self.warmup, "verify_cycles": self.verify_cycles,
               "objective": self.objective.to_mapping()}
        return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()

    def key(self) -> str:
        """SHA-256 of :func:`loop_settings`: traces and ``F*`` of another setting are not reused."""
        return hashlib.sha256(json.dumps(loop_settings(self.run), sort_keys=True).encode()).hexdigest()


def load_bench(plant: str, out: str | Path, cache: str | Path, configfiles: tuple[str, ...] = ()) -> Bench:
    """The study's setting: ``config/config.yaml`` (with ``config/swimmer.yaml`` for the swimmer) and
    ``configfiles``, with ``plant`` selected, one run (``main``) and the cache ``cache``.

    Raises
    ------
    SystemExit
        If ``plant`` is not in the plant registry, with a message naming it and the plants there are.
    """
    if plant not in PLANTS:
        raise SystemExit(f"--plant {plant}: there is no {plant!r} plant in the plant registry "
                         f"(fea/plants/registry.py has {sorted(PLANTS)})")
    plant_file = [REPO / "config" / "swimmer.yaml"] if plant == "swimmer" else []
    config = load_config_files([REPO / "config" / "config.yaml", *plant_file, *configfiles])
    config.update(plant=plant, cache_dir=str(Path(cache).resolve()), runs={"main": {}}, active_runs=[])
    run = resolve_runs(config)["main"]
    bench = Bench(config, run, Path(out) / plant, Path(cache))
    bench.out.mkdir(parents=True, exist_ok=True)
    write_plant_settings(run[plant], bench.settings_path)
    return bench
