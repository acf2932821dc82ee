"""Registry of the simulators behind ``python -m fea simulate --plant NAME``."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from fea.core.errors import SettingsError
from fea.core.record import Record
from fea.core.schedule import Schedule
from fea.plants.hydrogel import HydrogelSettings, simulate_hydrogel
from fea.plants.swimmer import SwimmerSettings, simulate_swimmer

__all__ = ["Plant", "PLANTS", "get_plant"]


@dataclass(frozen=True)
class Plant:
    """A simulator: how to validate its settings and how to run it."""

    name: str
    settings_from_mapping: Callable[[dict | None], object]
    simulate: Callable[[Schedule, object], Record]

    def canonical_settings(self, mapping: dict | None) -> dict:
        """Validated settings with every default filled in (the cache key's input)."""
        return self.settings_from_mapping(mapping).to_mapping()

    def run(self, settings: dict | None, schedule: Schedule) -> Record:
        """Validate ``settings`` and simulate ``schedule``."""
        return self.simulate(schedule, self.settings_from_mapping(settings))


PLANTS: dict[str, Plant] = {
    "swimmer": Plant("swimmer", SwimmerSettings.from_mapping, simulate_swimmer),
    "hydrogel": Plant("hydrogel", HydrogelSettings.from_mapping, simulate_hydrogel),
}


def get_plant(name: str) -> Plant:
    """The plant called ``name``, or a :class:`SettingsError` listing the known ones."""
    try:
        return PLANTS[name]
    except KeyError:
        raise SettingsError(f"unknown plant {name!r}; expected one of {sorted(PLANTS)}") from None
