"""Numerical studies quoted in docs/: ``python -m benchmarks.studies.<name>`` from the repository root."""
