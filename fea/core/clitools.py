"""Command-line plumbing shared by ``python -m fea`` and ``python -m analysis``."""

from __future__ import annotations

import argparse
import logging
import sys

__all__ = ["base_parser", "configure_logging"]


def base_parser(prog: str, description: str) -> tuple[argparse.ArgumentParser, argparse._SubParsersAction]:
    """A parser with ``-v/--verbose`` and a required sub-command."""
    parser = argparse.ArgumentParser(prog=prog, description=description)
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    return parser, parser.add_subparsers(dest="command", required=True)


def configure_logging(verbose: bool) -> None:
    """One log line per event on standard error (the workflow redirects it to the job's log)."""
    logging.basicConfig(level=logging.DEBUG if verbose else logging.INFO,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s", stream=sys.stderr)
