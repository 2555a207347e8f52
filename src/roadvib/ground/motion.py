"""Ground motion at receivers: the data type that flows from propagation to reception."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["GroundMotion"]


@dataclass(frozen=True, eq=False)
class GroundMotion:
    """Vertical surface motion at fixed receivers, on a uniform time grid.

    Parameters
    ----------
    time : ndarray, shape (n_time,)
        Uniform time grid [s].
    receivers : ndarray, shape (n_receivers, 2)
        Receiver positions (x, y) on the surface [m].
    displacement, velocity, acceleration : ndarray, shape (n_receivers, n_time)
        Vertical motion, **up positive** (z axis up, as a geophone reads it) [m], [m/s],
        [m/s²].
    metadata : dict
        Free-form provenance (propagator name, options), carried into results.
    """

    time: np.ndarray
    receivers: np.ndarray
    displacement: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    metadata: dict = field(default_factory=dict)

    def __post_init__(self):
        time = np.asarray(self.time, dtype=float)
        receivers = np.atleast_2d(np.asarray(self.receivers, dtype=float))
        if receivers.shape[-1] != 2:
            raise ValueError(f"receivers must have shape (n, 2) [m], got {receivers.shape}")
        shape = (receivers.shape[0], time.size)
        arrays = {}
        for name in ("displacement", "velocity", "acceleration"):
            arr = np.atleast_2d(np.asarray(getattr(self, name), dtype=float))
            if arr.shape != shape:
                raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
            arrays[name] = arr
        for name, arr in (("time", time), ("receivers", receivers), *arrays.items()):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def dt(self) -> float:
        """Time step [s]."""
        return float(self.time[1] - self.time[0])

    @property
    def sampling_rate(self) -> float:
        """Sampling rate [Hz]."""
        return 1.0 / self.dt

    @property
    def n_receivers(self) -> int:
        """Number of receivers."""
        return self.receivers.shape[0]

    @property
    def distance(self) -> np.ndarray:
        """Lateral distance |y| of each receiver from the road axis [m]."""
        return np.abs(self.receivers[:, 1])
