"""Measurements, numerical studies and tools of gelcrawl; not part of the installed package.

Every script runs as a module from the repository root, e.g.
``python -m benchmarks.perf.bench_crawler --help``:

``benchmarks.perf``
    timing and memory measurements (medians of repeated runs);
``benchmarks.studies``
    numerical studies whose numbers are quoted in ``docs/``;
``benchmarks.tools``
    harnesses and checks run by hand, by CI or by the tests (the report check, the kill harnesses, the fuzzer).

The scripts import one another by absolute name (``from benchmarks.perf.timing import timed``) and never
edit ``sys.path``. ``pyproject.toml`` ships only ``fea`` and ``analysis``, and neither imports from here.
"""
