"""Registry of the simulators behind ``python -m fea simulate --plant NAME``.

Each plant's module is imported on first use, so a command that never runs
the finite-element plant (a swimmer run, a cache hit) does not pay for
importing it and scipy.

The registry is the one list of plants: the ``fea simulate --plant`` choices,
and the workflow config's ``plant`` values and per-plant sections (each
generated from the plant's settings dataclass by :meth:`Plant.config_section`,
see :func:`analysis.pipeline.config.load_schema`).
"""

from __future__ import annotations

import importlib
import inspect
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from fea.core.errors import SettingsError
from fea.core.record import Record
from fea.core.resources import ResourceEstimate, ResourceLimits, check_estimate
from fea.core.schedule import Schedule
from fea.core.settings import settings_schema

__all__ = ["Plant", "PLANTS", "get_plant"]


@dataclass(frozen=True)
class Plant:
    """A simulator: how to validate its settings and how to run it."""

    name: str
    module: str
    settings_class: str
    simulate_function: str
    #: raised whenever a code change alters the records of unchanged settings (part of the cache key and the
    #: checkpoint fingerprint, so stale records are never served)
    revision: int = 1
    #: ``resources(settings, output_points) -> ResourceEstimate`` in ``module``: the simulation's DOFs and peak
    #: memory estimated from the settings alone (:mod:`fea.core.resources`); None: no estimate, no check
    resources_function: str | None = None
    #: the levels of the workflow's fine check of a run's answer when the config leaves them to the plant
    #: (``fine_check.levels: null``): finer discretisations, coarse to fine, each refined twice from the one
    #: before (the defaults the first); empty: no check
    fine_levels: tuple = field(default=(), hash=False)

    @property
    def settings_type(self) -> type:
        """The plant's settings dataclass (its fields use :func:`fea.core.settings.bounded`)."""
        return getattr(importlib.import_module(self.module), self.settings_class)

    @property
    def settings_from_mapping(self) -> Callable[[dict | None], object]:
        """Validate a settings mapping into the plant's settings object."""
        return self.settings_type.from_mapping

    def config_section(self) -> dict:
        """JSON Schema of the plant's section of the workflow config (every settings field, with its default)."""
        section = settings_schema(self.settings_type)
        section["description"] = (f"Settings of the {self.name} plant, used when plant: {self.name} "
                                  f"(generated from {self.module}.{self.settings_class}).")
        return section

    @property
    def simulate(self) -> Callable[[Schedule, object], Record]:
        """``simulate(schedule, settings) -> Record``."""
        return getattr(importlib.import_module(self.module), self.simulate_function)

    def canonical_settings(self, mapping: dict | None) -> dict:
        """Validated settings with every default filled in (the cache key's input)."""
        return self.settings_from_mapping(mapping).to_mapping()

    def estimate_resources(self, settings: dict | None, output_points: int) -> ResourceEstimate | None:
        """The simulation's estimated DOFs and peak memory with ``output_points`` outputs (None: no estimate).

        Validates ``settings`` first (a :class:`SettingsError` for a bad one); builds no mesh.
        """
        if self.resources_function is None:
            return None
        estimate = getattr(importlib.import_module(self.module), self.resources_function)
        return estimate(self.settings_from_mapping(settings), int(output_points))

    def check_resources(self, settings: dict | None, output_points: int, limits: ResourceLimits) -> None:
        """Raise a :class:`SettingsError` naming the settings, the estimate and the limit if it exceeds ``limits``."""
        check_estimate(self.estimate_resources(settings, output_points), limits)

    @property
    def checkpoints(self) -> bool:
        """Whether the plant's simulate function takes a ``checkpoint`` path (resumes mid-simulation)."""
        return "checkpoint" in inspect.signature(self.simulate).parameters

    def run(self, settings: dict | None, schedule: Schedule, checkpoint: str | Path | None = None) -> Record:
        """Validate ``settings`` and simulate ``schedule`` (keeping a checkpoint there if the plant can)."""
        if checkpoint is not None and self.checkpoints:
            return self.simulate(schedule, self.settings_from_mapping(settings), checkpoint=checkpoint)
        return self.simulate(schedule, self.settings_from_mapping(settings))


#: the crawler's finer meshes for its answer's fine check, each halving the one before in both directions
#: (docs/crawler.md, "Mesh convergence and the fine check": with the default mesh, three nested meshes)
CRAWLER_FINE_LEVELS = ({"element_length_m": 5e-5, "elements_per_layer": 2},
                       {"element_length_m": 2.5e-5, "elements_per_layer": 4})

PLANTS: dict[str, Plant] = {
    "swimmer": Plant("swimmer", "fea.plants.swimmer", "SwimmerSettings", "simulate_swimmer"),
    # hydrogel revision 2 and crawler revision 4: Newton's LU is fea.fem.sparse_lu's (refactorised on the
    # pattern's pivots; the crawler's column order COLAMD instead of MMD_AT_PLUS_A): records change in the
    # last bits; hydrogel revision 3 (crawler 7): the LU's row and column scales multiplied into one factor
    # before they scale the tangent
    "hydrogel": Plant("hydrogel", "fea.plants.hydrogel", "HydrogelSettings", "simulate_hydrogel", revision=3,
                      resources_function="hydrogel_resources"),
    # crawler revision 2: the body laid out B, linker, A (A, the larger bilayer, on the right: its crawl is +x);
    # each layer meshed at its own thickness over elements_per_layer (not the thinnest layer's); revision 3:
    # the last-resort retry factorises with the crawler's LU ordering, the rigid balance sums the friction in
    # compiled code (records change in the last bits)
    # revision 5: the default mesh 100 um along x, one element through each layer, 5 contact points per edge;
    # revision 6: the floor's terms and the rigid balance compiled (records change in the last bits);
    # revision 7: the whole rigid balance in one compiled call (its sums in point order), and the LU's
    # scales as one factor (Newton's iterates change at the solver's tolerances); revision 8: theta is zero in
    # the cured state (the cured axis from area centroids, as observed), per-segment contact statistics
    "crawler": Plant("crawler", "fea.plants.crawler", "CrawlerSettings", "simulate_crawler", revision=8,
                     resources_function="crawler_resources", fine_levels=CRAWLER_FINE_LEVELS),
}


def get_plant(name: str) -> Plant:
    """The plant called ``name``, or a :class:`SettingsError` listing the known ones."""
    try:
        return PLANTS[name]
    except KeyError:
        raise SettingsError(f"unknown plant {name!r}; expected one of {sorted(PLANTS)}") from None
