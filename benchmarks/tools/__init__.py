"""Harnesses and checks (report, kill and resume, fuzzing): ``python -m benchmarks.tools.<name>`` from the root."""
