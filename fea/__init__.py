"""Forward simulators for gelcrawl and the simulation record format.

``fea`` knows temperature schedules (piecewise-linear breakpoints) and plant
settings; it knows nothing about waveform parameters, phases or models, and it
never imports :mod:`analysis`.
"""

__all__ = ["__version__"]
__version__ = "0.1.0"
