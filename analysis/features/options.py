"""The feature options (cutoff, filter order, phase, Phaser order) and their allowed ranges.

A module of its own, without NumPy or h5py, so the command line checks the options before it reads
a record or simulates one, at no import cost.
"""

from __future__ import annotations

__all__ = ["FEATURE_RANGES", "check_feature_options"]

FEATURE_RANGES = {"cutoff_harmonics": (1.0, 1000.0), "filter_order": (1, 10), "phaser_order": (1, 1000)}
"""The allowed range of each numeric feature option: the config schema's ``features`` bounds (a test checks
that they agree), so the command line applies the same limits as the config."""


def check_feature_options(**options) -> None:
    """Raise a ValueError naming the option, its value and its range if a feature option is out of range.

    ``options`` are keyword arguments of :func:`extract_features`: the numbers of :data:`FEATURE_RANGES`
    (integers where the range is of integers) and ``phase`` (``"input"`` or ``"phaser"``).
    """
    for name, value in options.items():
        if name == "phase":
            if value not in ("input", "phaser"):
                raise ValueError(f"feature option phase = {value!r:.40}; expected 'input' or 'phaser'")
            continue
        low, high = FEATURE_RANGES[name]
        integer = isinstance(low, int)
        ok = (isinstance(value, int) if integer else isinstance(value, (int, float))) and not isinstance(value, bool)
        if not ok or not low <= value <= high:
            kind = "an integer" if integer else "a number"
            raise ValueError(f"feature option {name} = {value!r:.40}; expected {kind} in [{low:g}, {high:g}]")
