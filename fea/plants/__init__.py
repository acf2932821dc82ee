"""The simulators behind ``python -m fea simulate --plant NAME`` and their registry.

Imports :mod:`fea.fem` and :mod:`fea.core` only; the cache, the CLI and the verification suite sit above.
"""
