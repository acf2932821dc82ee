"""Registry of the simulators behind ``python -m fea simulate --plant NAME``.

Each plant's module is imported on first use, so a command that never runs
the finite-element plant (a swimmer run, a cache hit) does not pay for
importing it and scipy.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Callable

from fea.core.errors import SettingsError
from fea.core.record import Record
from fea.core.schedule import Schedule

__all__ = ["Plant", "PLANTS", "get_plant"]


@dataclass(frozen=True)
class Plant:
    """A simulator: how to validate its settings and how to run it."""

    name: str
    module: str
    settings_class: str
    simulate_function: str

    @property
    def settings_from_mapping(self) -> Callable[[dict | None], object]:
        """Validate a settings mapping into the plant's settings object."""
        return getattr(importlib.import_module(self.module), self.settings_class).from_mapping

    @property
    def simulate(self) -> Callable[[Schedule, object], Record]:
        """``simulate(schedule, settings) -> Record``."""
        return getattr(importlib.import_module(self.module), self.simulate_function)

    def canonical_settings(self, mapping: dict | None) -> dict:
        """Validated settings with every default filled in (the cache key's input)."""
        return self.settings_from_mapping(mapping).to_mapping()

    def run(self, settings: dict | None, schedule: Schedule) -> Record:
        """Validate ``settings`` and simulate ``schedule``."""
        return self.simulate(schedule, self.settings_from_mapping(settings))


PLANTS: dict[str, Plant] = {
    "swimmer": Plant("swimmer", "fea.plants.swimmer", "SwimmerSettings", "simulate_swimmer"),
    "hydrogel": Plant("hydrogel", "fea.plants.hydrogel", "HydrogelSettings", "simulate_hydrogel"),
}


def get_plant(name: str) -> Plant:
    """The plant called ``name``, or a :class:`SettingsError` listing the known ones."""
    try:
        return PLANTS[name]
    except KeyError:
        raise SettingsError(f"unknown plant {name!r}; expected one of {sorted(PLANTS)}") from None
