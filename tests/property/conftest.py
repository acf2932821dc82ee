"""Hypothesis profile of the property tests: ``ci`` (30 examples) unless HYPOTHESIS_PROFILE says otherwise."""

import os

from hypothesis import settings

import fuzz_cases  # noqa: F401 - registers the profiles

settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
