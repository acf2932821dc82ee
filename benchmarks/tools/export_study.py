"""Copy a sample-efficiency study's small files into a tracked folder, so that a killed study leaves its data.

A study's folder (``--out`` of :mod:`benchmarks.studies.sample_efficiency`) holds HDF5 records and a cache
that stay out of the repository; its traces, the peers' journals, ``results.json``, ``true_optimum.json``
and ``reference.json`` are small JSON files. This copies them to ``<to>/<plant>/<variant>/`` and writes,
for every loop seed without a finished trace, its verified runs so far as ``loop_seed<k>_interim.json``
(:mod:`benchmarks.tools.loop_interim`)::

    python -m benchmarks.tools.export_study results/se/acquire_trust --variant acquire_trust \\
        --configfile benchmarks/studies/variants/acquire_trust.yaml

A peer resumes from its copied journal (copy ``<method>_seed<k>_journal.json`` back to
``<out>/<plant>/<method>/seed<k>/journal.json``); a loop's interim file is its curve so far, read by
:func:`analysis.study.reference.best_verified`.
"""

from __future__ import annotations

import argparse
import logging
import re
import shutil
import sys
from pathlib import Path

from benchmarks.tools.loop_interim import interim_events
from fea.core.atomic import atomic_path, write_json_atomic

log = logging.getLogger("export_study")

#: the study's small files of a plant, by name
PLANT_FILES = ("results.json", "true_optimum.json", "reference.json")


def export_study(study: Path, to: Path, variant: str, configfiles: tuple[str, ...]) -> list[Path]:
    """Copy the small files of every plant under ``study`` to ``to/<plant>/<variant>``; return the written paths.

    A task's ``<method>/seed<k>/trace.json`` and ``journal.json`` become ``<method>_seed<k>_trace.json`` and
    ``<method>_seed<k>_journal.json``; a loop task without a trace gets ``loop_seed<k>_interim.json``.

    Parameters
    ----------
    study
        The study's output folder, holding one folder per plant.
    to
        The tracked folder (``docs/data/sample_efficiency``).
    variant
        The name of the study's variant (its folder under ``to/<plant>``).
    configfiles
        The study's config files, needed to read an unfinished loop's runs.
    """
    written = []
    plants = [p for p in sorted(study.iterdir()) if p.is_dir() and p.name in ("swimmer", "crawler")]
    if not plants:
        raise FileNotFoundError(f"no swimmer/ or crawler/ folder under {study}: is it a study's --out folder?")

    def copy(source: Path, target: Path) -> None:
        with atomic_path(target) as tmp:
            shutil.copyfile(source, tmp)
        written.append(target)

    for plant in plants:
        target = to / plant.name / variant
        target.mkdir(parents=True, exist_ok=True)
        for name in PLANT_FILES:
            if (plant / name).exists():
                copy(plant / name, target / name)
        for seed_dir in sorted(plant.glob("*/seed*")):
            seed = re.fullmatch(r"seed(\d+)", seed_dir.name)
            if seed is None:
                continue
            stem = f"{seed_dir.parent.name}_seed{seed.group(1)}"
            for name in ("trace.json", "journal.json"):
                if (seed_dir / name).exists():
                    copy(seed_dir / name, target / f"{stem}_{name}")
            if seed_dir.parent.name == "loop" and not (seed_dir / "trace.json").exists():
                events = interim_events(seed_dir, plant.name, configfiles)
                if events:
                    out = target / f"{stem}_interim.json"
                    write_json_atomic(out, {"folder": str(seed_dir), "events": events}, indent=1)
                    written.append(out)
    return written


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("study", type=Path, help="the study's --out folder")
    parser.add_argument("--variant", required=True, help="folder name under <to>/<plant>/")
    parser.add_argument("--configfile", nargs="*", default=[], help="the study's config files")
    parser.add_argument("--to", type=Path, default=Path("docs/data/sample_efficiency"))
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    written = export_study(args.study, args.to, args.variant, tuple(args.configfile))
    log.info("%d files written under %s", len(written), args.to)
    return 0


if __name__ == "__main__":
    sys.exit(main())
