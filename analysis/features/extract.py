"""Per-simulation features: shape, pose, body velocity, input and phase (docs/design.md, section 7.1).

``features.h5`` layout (every dataset has a ``units`` attribute)::

    /time_s          (n,)     s
    /u               (n,)     degC     input (bath temperature)
    /r               (n, d)            shape, attrs: names
    /r_dot           (n, d)   per s    shape velocity
    /pose            (n, 3)   m, m, rad
    /xi              (n, 3)   m/s, m/s, rad/s   body velocity in the body frame
    /phase           (n,)     rad      input-timing phase in [0, 2 pi)
    /cycle           (n,)     1        cycle index (-1 before, k after the last cycle)
    /cycle_displacement (k, 3) m, m, rad   g(start)^-1 g(end) of each cycle
    /cycle_params    (k, p)            attrs: names
    attrs: sim_id, record_key, body_length_m, warmup_cycles, plant

``Features.u_dot``, the input rate (K/s), is the derivative of the smoothed
``u``, computed on access (it is not stored).

``r``, ``u`` and the derivatives ``r_dot`` and ``xi`` come from the zero-phase
low-passed signals of :mod:`analysis.features.smoothing` (cutoff ``cutoff_harmonics``
over the shortest cycle time). Input and shape are filtered with the same
linear filter as the rates so that a linear actuator relation such as
``r_dot = c (g u - r)`` holds exactly between the filtered signals; filtering
only ``r_dot`` would misalign fast ramps. ``pose`` and the cycle
displacements are the recorded values.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from analysis.cycle.waveforms import cycle_bounds, input_phase
from analysis.features.options import check_feature_options
from analysis.features.phaser import estimate_phase
from analysis.features.smoothing import cutoff_for_cycles, lowpass, smooth_derivative
from fea.core import se2
from fea.core.atomic import atomic_path
from fea.core.record import Record

__all__ = ["Features", "cycle_displacements", "extract_features", "write_features", "read_features"]


@dataclass(frozen=True)
class Features:
    """Features of one simulation; shapes and units as in the module docstring."""

    sim_id: str
    plant: str
    record_key: str
    time_s: np.ndarray
    u: np.ndarray
    r: np.ndarray
    r_dot: np.ndarray
    shape_names: tuple[str, ...]
    shape_units: str
    pose: np.ndarray
    xi: np.ndarray
    phase: np.ndarray
    cycle: np.ndarray
    cycle_displacement: np.ndarray
    cycle_params: np.ndarray
    param_names: tuple[str, ...]
    body_length_m: float
    warmup_cycles: int

    @property
    def u_dot(self) -> np.ndarray:
        """Input rate (n,), K/s: the derivative of the smoothed input, as ``r_dot`` is of ``r``."""
        return np.gradient(self.u, self.time_s)

    @property
    def dx_percent(self) -> np.ndarray:
        """Forward displacement of each cycle in per cent of body length, shape (k,)."""
        return 100.0 * self.cycle_displacement[:, 0] / self.body_length_m


def _pose_at(time_s: np.ndarray, pose: np.ndarray, t: np.ndarray) -> np.ndarray:
    return np.column_stack([np.interp(t, time_s, pose[:, i]) for i in range(3)])


def cycle_displacements(time_s: np.ndarray, pose: np.ndarray, start_s: np.ndarray,
                        end_s: np.ndarray) -> np.ndarray:
    """Rigid motion over each cycle, in the body frame at the cycle's start.

    Parameters
    ----------
    time_s : ndarray, shape (n,)
    pose : ndarray, shape (n, 3)
        Continuous heading (not wrapped).
    start_s, end_s : ndarray, shape (k,)
        Cycle boundaries; poses are linearly interpolated there.

    Returns
    -------
    ndarray, shape (k, 3)
        ``g(start)^{-1} g(end)``: forward and lateral displacement (pose units)
        and the net turn (rad).
    """
    return se2.relative(_pose_at(time_s, pose, start_s), _pose_at(time_s, pose, end_s))


def extract_features(record: Record, sim_id: str = "", warmup_cycles: int = 0,
                     cutoff_harmonics: float = 48.0, filter_order: int = 4, phase: str = "input",
                     phaser_order: int = 10) -> Features:
    """Features of one record (see module docstring).

    Parameters
    ----------
    record : Record
        A record whose schedule carries cycle metadata.
    sim_id : str
        Label stored with the features.
    warmup_cycles : int
        Leading cycles to be excluded from fitting and statistics.
    cutoff_harmonics, filter_order : float, int
        Low-pass cutoff in harmonics of the shortest cycle, and Butterworth order.
    phase : {"input", "phaser"}
        Input-timing phase, or the Phaser estimate from the shape channels
        (order ``phaser_order``) shifted by the constant that best aligns it
        with the input phase, so that phase windows keep their meaning.
        Cycle labels always come from the input timing.
    """
    check_feature_options(cutoff_harmonics=cutoff_harmonics, filter_order=filter_order, phase=phase,
                          phaser_order=phaser_order)
    t = record.time_s
    if len(t) < 3:
        raise ValueError(f"record {record.key[:12]} has {len(t)} samples; at least 3 are needed")
    if not 0 <= warmup_cycles < record.cycle_params.shape[0]:
        raise ValueError(
            f"warmup_cycles = {warmup_cycles} must be in [0, {record.cycle_params.shape[0]}) "
            "for this record's cycles"
        )
    pose = record.pose.copy()
    pose[:, 2] = np.unwrap(pose[:, 2])
    start, _, end = cycle_bounds(record.schedule)
    cutoff = cutoff_for_cycles(end - start, cutoff_harmonics)
    r_smooth, r_dot = smooth_derivative(t, record.shape, cutoff, filter_order)
    u_smooth = lowpass(record.temperature_C, float(np.median(np.diff(t))), cutoff, filter_order)
    pose_smooth, pose_rate = smooth_derivative(t, pose, cutoff, filter_order)
    xi = se2.body_velocity(pose_smooth, pose_rate)
    phase_values, cycle = input_phase(t, record.schedule)
    if phase == "phaser":
        estimate = estimate_phase(record.shape, order=phaser_order, dt_s=float(np.median(np.diff(t))),
                                  cutoff_hz=cutoff)
        inside = (cycle >= 0) & (cycle < len(start))
        offset = np.angle(np.mean(np.exp(1j * (estimate[inside] - phase_values[inside]))))
        phase_values = np.mod(estimate - offset, 2 * np.pi)
        phase_values[phase_values >= 2 * np.pi] = 0.0
    elif phase != "input":
        raise ValueError(f"phase must be 'input' or 'phaser', got {phase!r}")
    return Features(
        sim_id=sim_id,
        plant=record.plant,
        record_key=record.key,
        time_s=t,
        u=u_smooth,
        r=r_smooth,
        r_dot=r_dot,
        shape_names=record.shape_names,
        shape_units=record.shape_units,
        pose=pose,
        xi=xi,
        phase=phase_values,
        cycle=cycle,
        cycle_displacement=cycle_displacements(t, pose, start, end),
        cycle_params=record.cycle_params,
        param_names=record.param_names,
        body_length_m=record.body_length_m,
        warmup_cycles=int(warmup_cycles),
    )


_DATASETS = {
    "time_s": "s", "u": "degC", "r": None, "r_dot": None, "pose": "m, m, rad",
    "xi": "m/s, m/s, rad/s", "phase": "rad", "cycle": "1", "cycle_displacement": "m, m, rad",
    "cycle_params": "per column, as named",
}


def write_features(path: str | Path, features: Features) -> None:
    """Write ``features`` atomically to an HDF5 file."""
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as f:
            for name, units in _DATASETS.items():
                if name == "r":
                    units = features.shape_units
                elif name == "r_dot":
                    units = f"{features.shape_units}/s"
                ds = f.create_dataset(name, data=getattr(features, name))
                ds.attrs["units"] = units
            f["r"].attrs["names"] = list(features.shape_names)
            f["cycle_params"].attrs["names"] = list(features.param_names)
            for name in ("sim_id", "plant", "record_key", "body_length_m", "warmup_cycles"):
                f.attrs[name] = getattr(features, name)


def read_features(path: str | Path) -> Features:
    """Read features written by :func:`write_features`."""
    def names(ds):
        return tuple(n.decode() if isinstance(n, bytes) else str(n) for n in ds.attrs["names"])

    with h5py.File(path, "r") as f:
        data = {name: f[name][()] for name in _DATASETS}
        return Features(
            sim_id=str(f.attrs["sim_id"]), plant=str(f.attrs["plant"]),
            record_key=str(f.attrs["record_key"]),
            shape_names=names(f["r"]), shape_units=str(f["r"].attrs["units"]),
            param_names=names(f["cycle_params"]), body_length_m=float(f.attrs["body_length_m"]),
            warmup_cycles=int(f.attrs["warmup_cycles"]), **data,
        )
