"""The loop's result files as typed records: an iteration's metrics, optimum, verification and gate.

Each file is one dataclass with one ``to_json`` (the mapping written, with its ``format`` version) and one
``from_json`` (which checks that version and every key). The step that writes a file builds the record;
every reader (the summary, the progress line, the studies) reads it back with ``read``, so no other
module spells out a key of these files. The run summary (``summary.json``) is
:class:`analysis.report.summary.RunSummary`, built from these records.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

from fea.core.atomic import read_json, write_json_atomic

__all__ = ["ResultFormatError", "to_mapping", "from_mapping", "ResultFile", "MeasuredCycle", "VerifiedCentre",
           "VerifiedOptimum", "Acquisition", "VerifiedAcquisition", "Verification", "FineCycle", "FineCheck",
           "SampledCycles", "Optimum", "IterationMetrics", "Gate"]

#: A field with this metadata is left out of the mapping when it is None (and may be absent when read).
OMIT_NONE = {"omit_none": True}


class ResultFormatError(ValueError):
    """A result file of another format version, or one that lacks a key; the message names file and key."""


def to_mapping(record: Any) -> Any:
    """A record as JSON types: dataclasses become mappings (fields in order), tuples lists."""
    if dataclasses.is_dataclass(record) and not isinstance(record, type):
        out = {}
        for f in dataclasses.fields(record):
            value = getattr(record, f.name)
            if value is None and f.metadata.get("omit_none"):
                continue
            out[f.name] = to_mapping(value)
        return out
    if isinstance(record, (list, tuple)):
        return [to_mapping(v) for v in record]
    if isinstance(record, dict):
        return {k: to_mapping(v) for k, v in record.items()}
    return record


def _record_type(hint: Any) -> type | None:
    """The dataclass a field holds (``X``, ``X | None`` or, item by item, ``list[X]``), or None."""
    if dataclasses.is_dataclass(hint):
        return hint
    if typing.get_origin(hint) is list:
        return _record_type(typing.get_args(hint)[0])
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        found = [a for a in typing.get_args(hint) if dataclasses.is_dataclass(a)]
        return found[0] if found else None
    return None


def from_mapping(cls: type, doc: Any, source: str) -> Any:
    """The record of type ``cls`` held by ``doc`` (a mapping from ``to_mapping``).

    Raises
    ------
    ResultFormatError
        If ``doc`` is not a mapping or lacks a field (``source`` and the key are named).
    """
    if not isinstance(doc, dict):
        raise ResultFormatError(f"{source}: expected a mapping, got {type(doc).__name__}")
    hints = typing.get_type_hints(cls)
    values = {}
    for f in dataclasses.fields(cls):
        if f.name not in doc:
            if f.metadata.get("omit_none"):
                values[f.name] = None
                continue
            raise ResultFormatError(f"{source}: no key {f.name!r}")
        value, inner = doc[f.name], _record_type(hints[f.name])
        if inner is None or value is None:
            values[f.name] = value
        elif typing.get_origin(hints[f.name]) is list:
            values[f.name] = [from_mapping(inner, v, f"{source}.{f.name}[{i}]") for i, v in enumerate(value)]
        else:
            values[f.name] = from_mapping(inner, value, f"{source}.{f.name}")
    return cls(**values)


class ResultFile:
    """A record stored as one JSON file, with a format version (``FORMAT``) written beside its fields."""

    FORMAT: ClassVar[str]

    def to_json(self) -> dict:
        """The file's mapping: ``format`` and every field."""
        return {"format": self.FORMAT, **to_mapping(self)}

    @classmethod
    def fields_of(cls, doc: dict, source: str) -> dict:
        """``doc`` without its ``format``; a :class:`ResultFormatError` if that is not :attr:`FORMAT`."""
        found = doc.get("format") if isinstance(doc, dict) else None
        if found != cls.FORMAT:
            raise ResultFormatError(f"{source}: format {found!r}, expected {cls.FORMAT!r}; the file was written by "
                                    f"another version of gelcrawl (rerun the job that writes it)")
        return {k: v for k, v in doc.items() if k != "format"}

    @classmethod
    def from_json(cls, doc: dict, source: str = "result") -> Any:
        """The record in ``doc``; a :class:`ResultFormatError` if its ``format`` is not :attr:`FORMAT`."""
        return from_mapping(cls, cls.fields_of(doc, source), source)

    @classmethod
    def read(cls, path: str | Path) -> Any:
        return cls.from_json(read_json(path, cls.__name__), str(path))

    def write(self, path: str | Path, indent: int | None = 1) -> None:
        write_json_atomic(path, self.to_json(), indent=indent)


@dataclass(frozen=True, kw_only=True)
class MeasuredCycle:
    """A periodic verification run, measured after its warm-up: displacement (%BL per cycle) and objective."""

    dx_verified_percent: float
    dx_verified_per_cycle: list[float]
    F_verified: float
    t_cycle_h: float


@dataclass(frozen=True, kw_only=True)
class VerifiedCentre(MeasuredCycle):
    """The iteration-0 box centre, verified, with the model's prediction of its ``F``."""

    F_pred: float

    @classmethod
    def of(cls, F_pred: float, measured: MeasuredCycle) -> VerifiedCentre:
        return cls(**to_mapping(measured), F_pred=float(F_pred))


@dataclass(frozen=True, kw_only=True)
class VerifiedOptimum(MeasuredCycle):
    """An iteration's optimum, verified: its parameters, prediction and measurement (``dx_rel_error`` is
    None when the verified dx is 0)."""

    params: dict[str, float]
    dx_pred_percent: float
    F_pred: float
    dx_rel_error: float | None

    @classmethod
    def of(cls, optimum: Optimum, measured: MeasuredCycle) -> VerifiedOptimum:
        """``optimum``'s prediction beside ``measured``; ``dx_rel_error`` is None when nothing moved."""
        dx = measured.dx_verified_percent
        return cls(**to_mapping(measured), params=optimum.params, dx_pred_percent=optimum.dx_pred_percent,
                   F_pred=optimum.F_pred, dx_rel_error=abs(optimum.dx_pred_percent / dx - 1) if dx else None)


@dataclass(frozen=True)
class Acquisition(ResultFile):
    """``acquisitions/acqNN.json``: the next cycle to verify, where the expected improvement over the best
    verified ``F`` is highest, and what the Gaussian process says there (``F`` in % body length per cycle).
    ``trust_length`` is the trust region's edge (box fractions), None when the whole box was searched;
    ``believed`` the earlier proposals of its batch in the process's data, None outside a batch;
    ``sampled`` the sampled simulations' cycles in the process's data and ``sampled_noise`` the variance
    they entered with ((% body length per cycle)^2), both None when the process used verified cycles only."""

    FORMAT: ClassVar[str] = "gelcrawl-acquisition/1"
    names: list[str]
    x: list[float]
    expected_improvement: float
    F_mean: float
    F_sd: float
    F_prior: float
    best_F: float
    prior: str
    points: int
    kernel: str
    wall_time_s: float
    trust_length: float | None = field(default=None, metadata=OMIT_NONE)
    believed: int | None = field(default=None, metadata=OMIT_NONE)
    sampled: int | None = field(default=None, metadata=OMIT_NONE)
    sampled_noise: float | None = field(default=None, metadata=OMIT_NONE)

    @property
    def params(self) -> dict[str, float]:
        return dict(zip(self.names, self.x))


@dataclass(frozen=True, kw_only=True)
class VerifiedAcquisition(MeasuredCycle):
    """An acquisition, verified: its parameters and the Gaussian process's mean and sd of ``F`` beside the
    measurement."""

    params: dict[str, float]
    F_mean: float
    F_sd: float
    expected_improvement: float

    @classmethod
    def of(cls, acquisition: Acquisition, measured: MeasuredCycle) -> VerifiedAcquisition:
        return cls(**to_mapping(measured), params=acquisition.params, F_mean=acquisition.F_mean,
                   F_sd=acquisition.F_sd, expected_improvement=acquisition.expected_improvement)


@dataclass(frozen=True)
class Verification(ResultFile):
    """``verify.json``: the iteration's optimum, (at iteration 0) the box centre and the acquisitions, simulated
    periodically."""

    FORMAT: ClassVar[str] = "gelcrawl-verification/2"
    optimum: VerifiedOptimum
    centre: VerifiedCentre | None = field(default=None, metadata=OMIT_NONE)
    acquisitions: list[VerifiedAcquisition] = field(default_factory=list)

    @property
    def best_F(self) -> float:
        """The best verified ``F`` of the iteration's runs (optimum, centre, acquisitions)."""
        return max([self.optimum.F_verified] + ([self.centre.F_verified] if self.centre else [])
                   + [a.F_verified for a in self.acquisitions])


@dataclass(frozen=True, kw_only=True)
class FineCycle:
    """One cycle of the fine check: its verified measurement on the run's settings and on each finer level.

    With two levels, ``order`` and ``dx_extrapolated_percent`` are the Richardson extrapolation of the three
    nested displacements (None when they do not converge monotonically, or with one level).
    ``discretisation_error`` is the run's ``dx`` against the extrapolation, or against the finest level
    without one: ``dx_verified_percent / reference - 1`` (None when the reference is 0)."""

    label: str
    params: dict[str, float]
    dx_verified_percent: float
    F_verified: float
    dx_levels_percent: list[float]
    F_levels: list[float]
    order: float | None
    dx_extrapolated_percent: float | None
    discretisation_error: float | None


@dataclass(frozen=True)
class FineCheck(ResultFile):
    """``fine_check/fine_check.json``: the run's answer (``final``, iteration ``iteration``'s ``source``) and
    the iteration-0 box centre simulated again on each of ``levels`` (plant settings changed, coarse to fine,
    refined by ``refinement_ratio`` from one to the next)."""

    FORMAT: ClassVar[str] = "gelcrawl-fine-check/1"
    levels: list[dict]
    refinement_ratio: float
    iteration: int
    source: str
    final: FineCycle
    centre: FineCycle | None = field(default=None, metadata=OMIT_NONE)


@dataclass(frozen=True)
class SampledCycles:
    """The iteration's sampled cycles after their warm-ups, scored: the best one and the means."""

    best_params: list[float]
    best_F: float
    best_dx_percent: float
    mean_dx_percent: float
    mean_F: float
    cycles: int


@dataclass(frozen=True)
class Optimum(ResultFile):
    """``optimum.json``: the model's optimum in the box, its prediction and the SLSQP starts.

    ``x`` is in the box's order ``names``; ``lambda_percent_per_h`` and ``parameterisation`` are the
    objective's (:meth:`analysis.optimise.objective.Objective.to_mapping`).
    """

    FORMAT: ClassVar[str] = "gelcrawl-optimum/1"
    names: list[str]
    x: list[float]
    F_pred: float
    dx_pred_percent: float
    t_cycle_h: float
    lambda_percent_per_h: float
    parameterisation: str
    centre_F_pred: float
    sampled: SampledCycles
    success: bool
    message: str
    nfev: int
    nit: int
    starts: list[dict]
    wall_time_s: float
    trust_region: dict | None = field(default=None, metadata=OMIT_NONE)

    @property
    def params(self) -> dict[str, float]:
        return dict(zip(self.names, self.x))

    def to_json(self) -> dict:
        return {**super().to_json(), "params": self.params}

    @classmethod
    def from_json(cls, doc: dict, source: str = "optimum") -> Optimum:
        return super().from_json({k: v for k, v in doc.items() if k != "params"}, source)


@dataclass(frozen=True)
class IterationMetrics(ResultFile):
    """``metrics.json``: the iteration's model scored on its held-out simulations, and what it was fitted on.

    The scores are :func:`analysis.model.metrics.evaluate_model`'s: one-step Gammas, free-run and
    per-phase errors. A batch fit adds its time and ridge penalties (and with candidate input orders the
    CV table, ``input_order_selection``); an adaptive fit its online Gammas.
    """

    FORMAT: ClassVar[str] = "gelcrawl-metrics/1"
    gamma_r_dot: float
    gamma_xi: float
    gamma_xi_measured_r_dot: float
    test_samples: int
    test_cycles: int
    free_run: dict
    per_phase: dict
    train_simulations: int
    train_sims: list[str]
    train_cycles: int
    model_params: dict
    fit_time_s: float | None = field(default=None, metadata=OMIT_NONE)
    alpha_actuator: float | None = field(default=None, metadata=OMIT_NONE)
    alpha_locomotion: float | None = field(default=None, metadata=OMIT_NONE)
    input_order_selection: dict | None = field(default=None, metadata=OMIT_NONE)
    online_gamma_r_dot: float | None = field(default=None, metadata=OMIT_NONE)
    online_gamma_xi: float | None = field(default=None, metadata=OMIT_NONE)

    @property
    def free_run_dx_rel_error(self) -> float:
        """The free-running prediction's relative error in mean dx."""
        return float(self.free_run["rel_error"])

    @classmethod
    def of(cls, scores: dict, **fitted: Any) -> IterationMetrics:
        """The record of :func:`analysis.model.metrics.evaluate_model`'s ``scores`` and the fit's fields."""
        return cls(**scores, **fitted)


@dataclass
class Gate(ResultFile):
    """``gate.json`` of an adaptive run's iteration: the training simulations streamed into the carried model.

    ``planned`` and ``simulated`` are simulation ids in plan order; ``gamma_actuator`` and
    ``gamma_locomotion`` the online Gammas after each simulated one; ``cycles`` the training cycles
    streamed; ``threshold`` is ``sampling.stop_at_gamma`` (None: the gate never stops) and ``min_cycles``
    ``sampling.gate_min_cycles``. Filled in as the stream goes, so not frozen.
    """

    FORMAT: ClassVar[str] = "gelcrawl-gate/1"
    threshold: float | None
    min_cycles: int
    planned: list[str]
    simulated: list[str] = field(default_factory=list)
    gamma_actuator: list[float] = field(default_factory=list)
    gamma_locomotion: list[float] = field(default_factory=list)
    cycles: int = 0
    stopped_early: bool = False

    def record(self, sim: str, cycles: int, gamma_actuator: float, gamma_locomotion: float) -> bool:
        """Add one streamed simulation; True when the gate opens (both Gammas at the threshold, after at least
        ``min_cycles`` training cycles), which stops the stream."""
        self.simulated.append(sim)
        self.cycles += int(cycles)
        self.gamma_actuator.append(float(gamma_actuator))
        self.gamma_locomotion.append(float(gamma_locomotion))
        opens = (self.threshold is not None and self.cycles >= self.min_cycles
                 and min(gamma_actuator, gamma_locomotion) >= self.threshold)
        if opens:
            self.stopped_early = len(self.simulated) < len(self.planned)
        return opens
