"""Save and load a fitted :class:`~analysis.chained.ChainedModel` as HDF5 (``model.h5``).

Layout (format ``gelcrawl-model/1``)::

    attrs: format, class, params (JSON of every hyperparameter), body_length_m_
    /limit_cycle/{r_series_, u_series_}
    /actuator/<learned array or scalar>   e.g. window_coef_, coef_series_, alpha_
    /locomotion/<learned array or scalar>

Every learned attribute is stored at full float64 precision, so a loaded
model reproduces the original's predictions bit for bit.
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np

from analysis.chained import ChainedModel
from analysis.models import ActuatorModel, LimitCycle, LocomotionModel
from fea.core.atomic import atomic_path

__all__ = ["MODEL_FORMAT", "save_model", "load_model"]

MODEL_FORMAT = "gelcrawl-model/1"


def _learned(est) -> dict:
    return {k: v for k, v in vars(est).items() if k.endswith("_") and not k.startswith("_")
            and isinstance(v, (np.ndarray, float, int, np.floating, np.integer))}


def _jsonable(value):
    if isinstance(value, (tuple, list, np.ndarray)):
        return [float(v) for v in value]
    return value


def save_model(model: ChainedModel, path: str | Path) -> None:
    """Write a fitted model atomically."""
    if not hasattr(model, "limit_cycle_"):
        raise ValueError("only a fitted model can be saved; call fit first")
    params = {k: _jsonable(v) for k, v in model.get_params().items()}
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as f:
            f.attrs["format"] = MODEL_FORMAT
            f.attrs["class"] = type(model).__name__
            f.attrs["params"] = json.dumps(params, sort_keys=True)
            f.attrs["body_length_m_"] = model.body_length_m_
            for name, est in (("limit_cycle", model.limit_cycle_), ("actuator", model.actuator_),
                              ("locomotion", model.locomotion_)):
                group = f.create_group(name)
                for key, value in _learned(est).items():
                    group.create_dataset(key, data=value)


def load_model(path: str | Path) -> ChainedModel:
    """Read a model written by :func:`save_model`."""
    path = Path(path)
    try:
        f = h5py.File(path, "r")
    except (OSError, FileNotFoundError) as exc:
        raise ValueError(f"cannot read model file {path}: {exc}") from None
    with f:
        if f.attrs.get("format") != MODEL_FORMAT:
            raise ValueError(f"{path} has format {f.attrs.get('format')!r}, expected {MODEL_FORMAT!r}")
        params = json.loads(f.attrs["params"])
        params["alphas"] = tuple(params["alphas"])
        model = ChainedModel(**params)
        local = model._local_params()
        lc = LimitCycle(params["limit_cycle_order"])
        act = ActuatorModel(**local)
        loc = LocomotionModel(**local, form=params["locomotion_form"])
        for name, est in (("limit_cycle", lc), ("actuator", act), ("locomotion", loc)):
            for key, ds in f[name].items():
                value = ds[()]
                setattr(est, key, float(value) if np.ndim(value) == 0 and key != "n_features_in_" else value)
        act.limit_cycle_ = lc
        loc.limit_cycle_ = lc
        model.limit_cycle_, model.actuator_, model.locomotion_ = lc, act, loc
        model.body_length_m_ = float(f.attrs["body_length_m_"])
    return model
