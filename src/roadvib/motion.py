"""Ground motion at receivers: the one data type that crosses from propagation to reception.

Every propagator's ``response`` returns a :class:`GroundMotion`; every metric and standard
takes one. It carries the samples, the receivers' positions and names, and its provenance:
a list of processing steps, each a plain dict, in the order they happened (ObsPy's
``Trace.stats.processing`` is the model), so a result says how it was made.
"""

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
        What made it (propagator, options), carried into results.
    names : tuple of str, optional
        Receiver names; default ``r0``, ``r1``, ...
    processing : tuple of dict
        Provenance: the processing steps, oldest first, each ``{"step": name, ...}``.
    """

    time: np.ndarray
    receivers: np.ndarray
    displacement: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    metadata: dict = field(default_factory=dict)
    names: tuple = ()
    processing: tuple = ()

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
        names = tuple(str(n) for n in self.names) or tuple(f"r{k}" for k in range(shape[0]))
        if len(names) != shape[0]:
            raise ValueError(f"names must name the {shape[0]} receivers, got {len(names)} names")
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "processing", tuple(dict(p) for p in self.processing))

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

    def select(self, rows) -> GroundMotion:
        """The motion of some receivers: ``rows`` is a slice, indices or a boolean mask.

        The metadata and the processing history are kept; the selection is appended to it.
        """
        index = np.arange(self.n_receivers)[rows]
        index = np.atleast_1d(index)
        return GroundMotion(
            self.time,
            self.receivers[index],
            self.displacement[index],
            self.velocity[index],
            self.acceleration[index],
            dict(self.metadata),
            tuple(self.names[k] for k in index),
            (*self.processing, {"step": "select", "receivers": [self.names[k] for k in index]}),
        )

    def with_names(self, names) -> GroundMotion:
        """The same motion with these receiver names."""
        return GroundMotion(
            self.time,
            self.receivers,
            self.displacement,
            self.velocity,
            self.acceleration,
            dict(self.metadata),
            tuple(names),
            self.processing,
        )
