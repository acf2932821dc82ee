"""Hypothesis strategies and checks for fuzzing the command lines and their input files.

``python -m analysis schedule`` (cycle values, cycle counts, initial temperatures, samples files) and
``python -m fea simulate`` (every plant, settings files drawn from the plant's settings schema, schedule
files) are run in process through their ``main``. Every example must end in exit 0 or in exit 2 with
exactly one error line (argparse's usage errors included), never an exception out of ``main``. Each
example also runs under :mod:`tracemalloc` and must peak below :data:`MEMORY_BOUND_BYTES`.

The finite-element plants are not simulated here (that is the FE tests' and the robustness benchmarks'
job): their ``run`` stops at a sentinel once the CLI has validated every input, so the fuzz reaches
every check the CLI makes before the solver starts. The swimmer runs for real on schedules up to 20 h.
"""

from __future__ import annotations

import contextlib
import io
import json
import logging
import tempfile
import tracemalloc
from pathlib import Path

import yaml
from hypothesis import strategies as st

from analysis.pipeline.cli import main as analysis_main
from fea.cli import main as fea_main
from fea.core.settings import settings_schema
from fea.plants.registry import PLANTS, Plant
from fuzz_cases import CASES as INPUT_CASES
from fuzz_cases import _bad, _confused, _one_in, schedule_file_inputs, value_for, weird

__all__ = ["MEMORY_BOUND_BYTES", "settings_file_inputs", "schedule_argv_inputs",
           "simulate_inputs", "samples_file_inputs", "check_schedule_cli", "check_simulate_cli",
           "check_samples_file", "within_memory", "CASES", "ALL_CASES"]

MEMORY_BOUND_BYTES = 1 << 30
"""Most memory (tracemalloc's peak of Python and NumPy allocations) one fuzzed example may take."""

_SCRATCH = tempfile.TemporaryDirectory(prefix="gelcrawl-fuzz-cli-")
_SWIMMER_RUN_LIMIT_S = 20 * 3600.0


class _WouldSimulate(Exception):
    """Raised instead of running a finite-element simulation: every input check has passed."""


def within_memory(check):
    """``check`` wrapped so that it fails when an example's traced peak exceeds :data:`MEMORY_BOUND_BYTES`."""
    def bounded(value):
        tracemalloc.start()
        try:
            outcome = check(value)
            peak = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
        assert peak < MEMORY_BOUND_BYTES, f"example peaked at {peak / 2**20:.0f} MiB: {value!r:.300}"
        return outcome

    bounded.__name__ = check.__name__
    bounded.__doc__ = check.__doc__
    return bounded


# --- settings and schedule files --------------------------------------------------------------------

@st.composite
def settings_file_inputs(draw, plant: str) -> str:
    """The text of an ``S.yaml`` for ``plant``: a few keys from its settings schema, some confused."""
    properties = settings_schema(PLANTS[plant].settings_type)["properties"]
    keys = draw(st.sets(st.sampled_from(sorted(properties)), max_size=5))
    mapping = {k: draw(_one_in(6).flatmap(lambda bad, k=k: _confused(properties[k]) if bad
                                          else value_for(properties[k]))) for k in keys}
    if draw(_one_in(15)):
        mapping["no_such_setting"] = 1.0
    if draw(_one_in(20)):
        return draw(st.sampled_from(["[1, 2]", "a: [", "\t- x", "- " * 50 + "1", "a: &x [*x]", ""]))
    return yaml.safe_dump(mapping, default_flow_style=True)


@st.composite
def simulate_inputs(draw) -> tuple[str, str, bytes]:
    """A plant name (one in 20 unknown), its settings file text and a schedule file's bytes."""
    plant = draw(st.sampled_from(sorted(PLANTS)))
    settings = draw(settings_file_inputs(plant))
    if draw(_one_in(20)):
        plant = draw(st.sampled_from(["Swimmer", "", "crawlr"]))
    return plant, settings, draw(schedule_file_inputs())


def _run_main(main, argv: list[str]) -> tuple[int, list[str], str]:
    """Run a CLI's ``main`` in process: its exit status, its ERROR log lines and what it wrote to stderr."""
    records: list[logging.LogRecord] = []

    class Collect(logging.Handler):
        def emit(self, record: logging.LogRecord) -> None:
            records.append(record)

    handler = Collect(logging.ERROR)
    loggers = [logging.getLogger(name) for name in ("fea", "analysis")]
    for logger in loggers:
        logger.addHandler(handler)
    stderr = io.StringIO()
    try:
        with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()):
            try:
                rc = main(argv)
            except SystemExit as exc:  # argparse's usage errors
                rc = exc.code
    finally:
        for logger in loggers:
            logger.removeHandler(handler)
    return rc, [r.getMessage() for r in records], stderr.getvalue()


def _expect_clean_exit(rc, errors: list[str], stderr: str, argv: list[str]) -> str:
    assert rc in (0, 2), f"exit {rc!r} for {argv!r}: {errors or stderr!r:.400}"
    if rc == 0:
        assert not errors, f"exit 0 with errors for {argv!r}: {errors!r:.400}"
        return "accepted"
    usage_error = [line for line in stderr.splitlines() if ": error: " in line]
    assert len(errors) + len(usage_error) == 1, f"not one error line for {argv!r}: {errors!r} {stderr!r:.400}"
    assert "\n" not in (errors or usage_error)[0], f"multi-line message for {argv!r}: {errors!r:.400}"
    return "rejected"


@contextlib.contextmanager
def _fe_plants_stop_before_the_solver():
    """``Plant.run`` raises :class:`_WouldSimulate` for the FE plants and for long swimmer schedules."""
    original = Plant.run

    def run(self, settings, schedule, checkpoint=None):
        self.settings_from_mapping(settings)  # validated, as the real run does first
        if self.name == "swimmer" and schedule.duration_s <= _SWIMMER_RUN_LIMIT_S:
            return original(self, settings, schedule, checkpoint)
        raise _WouldSimulate(self.name)

    Plant.run = run
    try:
        yield
    finally:
        Plant.run = original


def check_simulate_cli(case: tuple[str, str, bytes]) -> str:
    """``python -m fea simulate --plant P --settings S.yaml --schedule W.json --out R.h5`` on the case's files."""
    plant, settings, schedule = case
    folder = Path(_SCRATCH.name)
    (folder / "S.yaml").write_text(settings)
    (folder / "W.json").write_bytes(schedule)
    out = folder / "R.h5"
    out.unlink(missing_ok=True)
    argv = ["simulate", "--plant", plant, "--settings", str(folder / "S.yaml"), "--schedule",
            str(folder / "W.json"), "--out", str(out)]
    with _fe_plants_stop_before_the_solver():
        try:
            rc, errors, stderr = _run_main(fea_main, argv)
        except _WouldSimulate:
            return "accepted"
    outcome = _expect_clean_exit(rc, errors, stderr, argv)
    assert (outcome == "accepted") == out.exists(), f"record written = {out.exists()} after exit {rc}: {argv!r}"
    return outcome


_CYCLE_VALUES = {
    "symmetric": (st.floats(0, 44), st.floats(45, 100), st.floats(0.05, 12), st.floats(1 / 32, 1)),
    "six": (st.floats(0, 44), st.floats(0.03, 8), st.floats(1 / 32, 1), st.floats(45, 100), st.floats(0.03, 4),
            st.floats(1 / 32, 1)),
}
_EXTREMES = st.sampled_from(["-300", "1000", "1e300", "-1e300", "nan", "inf", "0", "1e-9", "abc", "2.0", "-0"])


@st.composite
def schedule_argv_inputs(draw) -> list[str]:
    """Arguments of ``python -m analysis schedule --cycle ...``: values in range, extremes and junk."""
    parameterisation = draw(st.sampled_from(["symmetric", "six"]))
    values = [draw(_one_in(8).flatmap(lambda bad, s=s: _EXTREMES if bad else s.map(repr)))
              for s in _CYCLE_VALUES[parameterisation]]
    if draw(_one_in(12)):
        values = values[: draw(st.integers(0, len(values) - 1))]
    argv = ["schedule", "--cycle", *values]
    if parameterisation == "six" or draw(_one_in(10)):
        argv += ["--parameterisation", parameterisation if draw(st.booleans()) else "sixx"]
    if draw(st.booleans()):
        argv += ["--cycles", draw(st.one_of(st.integers(-3, 600).map(str), st.integers(1, 10**8).map(str),
                                            st.sampled_from(["2.0", "x", "1e3", ""])))]
    if draw(_one_in(3)):
        argv += ["--initial-temperature", draw(st.one_of(st.floats(0, 100).map(repr), _EXTREMES))]
    return argv


def check_schedule_cli(argv: list[str]) -> str:
    """Run ``python -m analysis schedule`` with ``argv`` and ``--out`` a scratch file."""
    out = Path(_SCRATCH.name) / "W_out.json"
    out.unlink(missing_ok=True)
    argv = argv + ["--out", str(out)]
    rc, errors, stderr = _run_main(analysis_main, argv)
    outcome = _expect_clean_exit(rc, errors, stderr, argv)
    assert (outcome == "accepted") == out.exists(), f"schedule written = {out.exists()} after exit {rc}: {argv!r}"
    return outcome


_VALID_SAMPLES = {
    "parameterisation": "symmetric", "initial_temperature_C": 50.0, "param_names": ["T_low", "T_high", "t_cycle",
                                                                                   "eta_ramp"],
    "simulations": [{"id": "train00", "role": "train", "warmup_cycles": 1,
                     "cycle_params": [[30.5, 55.0, 5.0, 0.5], [25.0, 60.0, 3.0, 0.25]]}],
}


@st.composite
def samples_file_inputs(draw) -> tuple[bytes, str]:
    """The bytes of a ``samples.json`` (a valid one with a key changed, removed or junked) and a ``--sim``."""
    doc = json.loads(json.dumps(_VALID_SAMPLES))
    mutation = draw(st.sampled_from(["none", "drop", "junk", "params", "list", "bytes", "deep"]))
    if mutation == "drop":
        doc.pop(draw(st.sampled_from(sorted(doc))))
    elif mutation == "junk":
        doc[draw(st.sampled_from(sorted(doc)))] = draw(_bad)
    elif mutation == "params":
        row = draw(st.lists(weird(st.floats(0, 100), 3), min_size=0, max_size=7))
        doc["simulations"][0]["cycle_params"] = draw(st.sampled_from([[row], row, [row, "x"], []]))
    elif mutation == "list":
        doc = [doc]
    text = json.dumps(doc, default=str).encode()
    if mutation == "bytes":
        text = draw(st.sampled_from([text[: len(text) // 2], b"\xff" + text, b"", b"{" * 5000]))
    elif mutation == "deep":
        text = b"[" * 100_000 + b"]" * 100_000
    sim = draw(st.sampled_from(["train00", "train00", "test00", "", "simulations"]))
    return text, sim


def check_samples_file(case: tuple[bytes, str]) -> str:
    """``python -m analysis schedule --samples samples.json --sim ID`` on the case's file."""
    content, sim = case
    path = Path(_SCRATCH.name) / "samples.json"
    path.write_bytes(content)
    return check_schedule_cli(["schedule", "--samples", str(path), "--sim", sim])


CASES = {
    "simulate_cli": (simulate_inputs, check_simulate_cli),
    "schedule_cli": (schedule_argv_inputs, check_schedule_cli),
    "samples_file": (samples_file_inputs, check_samples_file),
}
"""The command-line strategies and their checks."""

ALL_CASES = {name: (strategy, within_memory(check)) for name, (strategy, check) in {**INPUT_CASES, **CASES}.items()}
"""Every fuzzed input kind (:data:`fuzz_cases.CASES` and the command lines), each check under the memory bound."""
