"""Moving axle loads on the 3-D box model: loads onto nodes, the time loop, band limiting.

The stages of :meth:`roadvib.fem.box3d.propagator.FEM3D.response` after the model is built:
:func:`axle_nodal_forces` shares each axle's contact force between the nodes of the loaded
surface element (bilinear shape functions at its current position: the resultant and its
point of application are exact at every step), :func:`march_moving_loads` runs the Newmark
steps and records the vertical motion at the receivers (interpolated the same way), and
:func:`lowpass` band-limits the output like the analytical moving-load superposition.
"""

from __future__ import annotations

import numpy as np

from roadvib.fem.box3d.mesh import BoxMesh, surface_weights
from roadvib.ground.moving import band_rolloff

__all__ = ["axle_nodal_forces", "lowpass", "march_moving_loads"]


def lowpass(x: np.ndarray, dt: float, f_max: float) -> np.ndarray:
    """Zero-phase low-pass along the last axis: 1 up to 0.9 f_max, half-cosine to 0 at
    f_max (the roll-off of the analytical moving-load superposition), zero-padded."""
    n = x.shape[-1]
    n_fft = 2 * n
    gain = band_rolloff(np.fft.rfftfreq(n_fft, dt), f_max)
    return np.fft.irfft(np.fft.rfft(x, n=n_fft, axis=-1) * gain, n=n_fft, axis=-1)[..., :n]


def axle_nodal_forces(mesh: BoxMesh, loads, time, share: float = 1.0):
    """The axle loads as vertical nodal forces at every step.

    Each axle's contact force, linear in time between load samples, is shared between the
    four surface nodes of the element under its position with the bilinear shape functions
    (weights sum to one: the resultant and its point of application are exact).

    Parameters
    ----------
    mesh : BoxMesh
        The mesh (its surface).
    loads : roadvib.loads.MovingLoads
        Axle positions [m] and forces [N], pressing down positive.
    time : ndarray, shape (n_steps,)
        Step times [s].
    share : float
        Share of each force the model carries [-] (1/2 on the half model with the symmetry
        plane through the wheel track).

    Returns
    -------
    index : ndarray of int, shape (n_steps, 4 n_axles, 3)
        (k, j, i) of the loaded nodes (unpadded) at each step.
    force : ndarray, shape (n_steps, 4 n_axles)
        Their vertical forces [N], z up.
    """
    n_steps = np.size(time)
    pos = np.stack([np.interp(time, loads.time, p) for p in loads.position])
    frc = np.stack([np.interp(time, loads.time, p) for p in loads.force])
    y_track = np.full(pos.shape, loads.track_offset)
    idx, wts = surface_weights(mesh, pos.ravel(), y_track.ravel())
    nodal = -share * wts * frc.ravel()[:, None]  # (n_axles * n_steps, 4), z up
    n_ax = loads.n_axles
    idx = idx.reshape(n_ax, n_steps, 4, 3).transpose(1, 0, 2, 3).reshape(n_steps, -1, 3)
    nodal = nodal.reshape(n_ax, n_steps, 4).transpose(1, 0, 2).reshape(n_steps, -1)
    return idx, nodal


def march_moving_loads(model, index, force, r_index, r_weight, every, bar=None, progress=None):
    """The time loop of :meth:`FEM3D.response`: Newmark steps from rest under the nodal
    forces of :func:`axle_nodal_forces`, the vertical motion at the receivers stored every
    ``every`` steps.

    Parameters
    ----------
    model : BoxModel
        The model, its time step set.
    index, force : ndarray
        Loaded nodes (n_steps, n, 3) and their vertical forces (n_steps, n) [N], z up.
    r_index, r_weight : ndarray
        Receivers' surface nodes (n_rec, 4, 3) and bilinear weights (n_rec, 4)
        (:meth:`BoxModel.surface_weights`).
    every : int
        Steps per output sample.
    bar : callable, optional
        Called as ``bar(200)`` every 200 steps (a progress bar's update).
    progress : callable, optional
        Called as ``progress(done, total)`` every 200 steps.

    Returns
    -------
    displacement, velocity, acceleration : ndarray, shape (n_rec, (n_steps - 1) // every + 1)
        Vertical motion at the receivers [m, m/s, m/s²], z up.

    Raises
    ------
    FloatingPointError
        If the integration diverged.
    """
    n_steps = index.shape[0]
    n_out = (n_steps - 1) // every + 1
    r_k, r_j, r_i = (r_index[..., c] + 1 for c in range(3))  # padded

    def receivers_uz(field):
        return np.sum(field[2, r_k, r_j, r_i] * r_weight, axis=1)

    def load_at(n):
        return (index[n, :, 0], index[n, :, 1], index[n, :, 2]), force[n]

    disp = np.empty((r_index.shape[0], n_out))
    vel = np.empty_like(disp)
    acc = np.empty_like(disp)
    state = model.state()
    model.set_initial_load(state, *load_at(0))
    for n in range(n_steps):
        if n % every == 0:  # an output sample
            col = n // every
            disp[:, col] = receivers_uz(state.d)
            vel[:, col] = receivers_uz(state.v)
            acc[:, col] = receivers_uz(state.a)
        if n + 1 < n_steps:
            model.step(state, *load_at(n + 1))
        if n % 200 == 199:
            if bar is not None:
                bar(200)
            if progress is not None:
                progress(n + 1, n_steps)
    if not np.all(np.isfinite(disp)):
        raise FloatingPointError("time integration diverged (unstable step)")
    return disp, vel, acc
