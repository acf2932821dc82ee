"""Check the HTML report in headless chromium: ``python benchmarks/check_report.py --report report.html``.

The checks live in :mod:`analysis.report.browser` (which the tests use too); this script runs them.
"""

from analysis.report.browser import main

if __name__ == "__main__":
    raise SystemExit(main())
