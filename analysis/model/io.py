"""Save and load a fitted :class:`~analysis.model.chained.ChainedModel` as HDF5 (``model.h5``).

Layout (format ``gelcrawl-model/3``)::

    attrs: format, class, params (JSON of describe(model)), body_length_m_
    /limit_cycle/{r_series_, u_series_}
    /actuator/<learned array or scalar>   e.g. window_coef_, coef_series_, alpha_
    /locomotion/<learned array or scalar>

The hyperparameters are written and read through ``get_params``:
:func:`describe` turns an estimator into ``{"class": name, "params": {...}}``,
nesting its estimator-valued parameters (the chained model's parts, the
locomotion form), and :func:`build` makes the estimator back from it. Every
learned attribute (a name ending in ``_``) is stored at full float64
precision, so a loaded model reproduces the original's predictions bit for
bit.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from analysis.model.adaptive import AdaptiveActuatorModel, AdaptiveLocomotionModel
from analysis.model.chained import ChainedModel
from analysis.model.forms import FreeForm, KinematicForm
from analysis.model.local import ActuatorModel, LimitCycle, LocomotionModel
from fea.core.atomic import atomic_path

__all__ = ["MODEL_FORMAT", "describe", "build", "save_model", "load_model"]

MODEL_FORMAT = "gelcrawl-model/3"
_CLASSES = {cls.__name__: cls for cls in (ChainedModel, LimitCycle, ActuatorModel, LocomotionModel, KinematicForm,
                                          FreeForm, AdaptiveActuatorModel, AdaptiveLocomotionModel)}
_PARTS = ("limit_cycle", "actuator", "locomotion")


def describe(obj: Any) -> Any:
    """A JSON-able description of an estimator's hyperparameters (through ``get_params(deep=False)``).

    Estimators and locomotion forms become ``{"class": name, "params": {...}}``; tuples and
    arrays become lists of numbers; other values are kept.
    """
    if hasattr(obj, "get_params"):
        return {"class": type(obj).__name__, "params": {k: describe(v) for k, v in obj.get_params(deep=False).items()}}
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {"class": type(obj).__name__, "params": {f.name: describe(getattr(obj, f.name))
                                                         for f in dataclasses.fields(obj)}}
    if isinstance(obj, (tuple, list, np.ndarray)):
        return [float(v) for v in obj]
    return obj


def build(doc: Any) -> Any:
    """The estimator (or value) that :func:`describe` described; lists become tuples.

    Raises
    ------
    ValueError
        For a class that is not one of the model's.
    """
    if isinstance(doc, dict) and set(doc) == {"class", "params"}:
        if doc["class"] not in _CLASSES:
            raise ValueError(f"unknown model class {doc['class']!r}; expected one of {sorted(_CLASSES)}")
        return _CLASSES[doc["class"]](**{k: build(v) for k, v in doc["params"].items()})
    if isinstance(doc, list):
        return tuple(doc)
    return doc


def _learned(est) -> dict:
    return {k: v for k, v in vars(est).items() if k.endswith("_") and not k.startswith("_")
            and isinstance(v, (np.ndarray, float, int, np.floating, np.integer))}


def _scalar(value: Any) -> Any:
    """A stored learned attribute as fit leaves it: a Python int or float for a scalar, else the array."""
    if np.ndim(value) != 0:
        return value
    return int(value) if np.issubdtype(np.asarray(value).dtype, np.integer) else float(value)


def save_model(model: ChainedModel, path: str | Path) -> None:
    """Write a fitted model atomically."""
    if not hasattr(model, "limit_cycle_"):
        raise ValueError("only a fitted model can be saved; call fit first")
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as f:
            f.attrs["format"] = MODEL_FORMAT
            f.attrs["class"] = type(model).__name__
            f.attrs["params"] = json.dumps(describe(model), sort_keys=True)
            f.attrs["body_length_m_"] = model.body_length_m_
            for name in _PARTS:
                group = f.create_group(name)
                for key, value in _learned(getattr(model, name + "_")).items():
                    group.create_dataset(key, data=value)


def load_model(path: str | Path) -> ChainedModel:
    """Read a model written by :func:`save_model`.

    Raises
    ------
    ValueError
        If the file cannot be read or has another format.
    """
    path = Path(path)
    try:
        f = h5py.File(path, "r")
    except (OSError, FileNotFoundError) as exc:
        raise ValueError(f"cannot read model file {path}: {exc}") from None
    with f:
        if f.attrs.get("format") != MODEL_FORMAT:
            raise ValueError(f"{path} has format {f.attrs.get('format')!r}, expected {MODEL_FORMAT!r}")
        model = build(json.loads(f.attrs["params"]))
        parts = dict(zip(_PARTS, model._parts()))
        for name, est in parts.items():
            # the learned state, as fit leaves it (the names come from _learned: all end in "_")
            est.__dict__.update({key: _scalar(ds[()]) for key, ds in f[name].items()})
        parts["actuator"].limit_cycle_ = parts["locomotion"].limit_cycle_ = parts["limit_cycle"]
        model.limit_cycle_, model.actuator_, model.locomotion_ = parts["limit_cycle"], parts["actuator"], \
            parts["locomotion"]
        model.body_length_m_ = float(f.attrs["body_length_m_"])
    return model
