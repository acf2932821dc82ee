"""Timing and memory measurements: ``python -m benchmarks.perf.<name>`` from the repository root."""
