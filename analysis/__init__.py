"""Data side of gelcrawl: waveforms, sampling, features, models, optimisation, summaries.

``analysis`` reads simulation records only through the documented record
format (:mod:`fea.core.record`).
"""

__all__ = ["__version__"]
__version__ = "0.1.0"
