"""Vibration maps: the ground motion of a pass on a plan grid of receivers, by FFT along x.

A consultant's plan-view map wants the motion at thousands of receivers: x along the road
every ~1 m, y on both sides of it. A direct superposition (:mod:`roadvib.ground.site`) holds
the Green's functions from every path point to every receiver at every frequency, ~70 GB
for the paper's case study on 3,500 receivers. The structure of the map removes that:

- **Grid on the path points.** The map's x spacing is a whole multiple s of the path
  spacing Δx (s = round(spacing / Δx)), its nodes x_k = x_p0 + (i_0 + k s) Δx on the path
  grid's lattice (x_p0 its first point). The displacement spectrum at (x_k, y)

      U(x_k, y, f) = Σ_l Σ_p Q_lp(f) G(|i_0 + k s - p| Δx, |y - y_l|, f)

  (Q_lp the spectrum of path point p's force on wheel line l, :mod:`roadvib.ground.moving`)
  is for each lateral offset and frequency a discrete convolution along x of Q with the
  kernel G(j Δx) (j = i - p), sampled at every s-th output. It is done by FFTs over an
  x-period N = s M >= (n_x - 1) s + n_points (no wrap-around onto the outputs), and
  the every-s-th sampling by folding the spectrum onto M bins before an M-point inverse
  FFT (exact: the outputs needed sit at multiples of s).
- **Shared offsets.** Only |y - y_l| enters the kernel: the rows of the map with the same
  offsets from every wheel line (y and -y for one line at y = 0) are computed once, and
  the kernels of all rows and lines come from the distinct offsets.
- **A 1-D table.** ``green_zz`` is evaluated once on a distance grid covering every
  kernel distance hypot(j Δx, dy) (:func:`roadvib.ground.moving.distance_grid`: step
  <= d/12 and <= λ_min/12), band roll-off applied: the prepared part,
  :func:`build_map_table` (:attr:`MapGeometry.table_bytes`; 15 MB for the case study).
  Per frequency block the kernels are interpolated from it by cubic splines (as
  :func:`roadvib.ground.moving.green_table` does); ``exact_distances=True`` evaluates
  every distinct kernel distance instead (small maps: the table is then n_dy (J + 1) rows).

Everything else is the direct superposition's: the path grid and spacing rule, the padding,
the frequencies and the half-cosine roll-off of :func:`roadvib.ground.site.site_geometry`
(computed for the map's corners and the rows nearest each wheel line, so they are what a
direct response on all the grid's receivers would use), the force distribution
(:func:`~roadvib.ground.moving.distribute_forces`) and the transform back, **up positive**
(:func:`~roadvib.ground.moving.to_time_domain`). Up to the interpolation of the table the
map is the direct response at its nodes (round-off with exact distances; tested in
``tests/validation/test_vibration_map.py``).

The receivers' time histories are transformed back block by block and reduced at once by a
``reception`` callable (GroundMotion -> numbers per receiver, e.g.
:func:`roadvib.reception.assessment.map_metrics`: PPV and the 5–30 Hz band level; a callable because
propagation does not import reception), so the map never holds n_receivers × n_time
arrays; the histories of a few named points are kept.

Memory (:attr:`MapGeometry.fixed_bytes` and ``metadata['block_bytes']``, known before the
work): held throughout, the table (16 n_nodes n_freq bytes), the path points' force spectra
(16 n_points n_freq per line) and the map's spectra (16 n_sig n_x n_freq, n_sig the
distinct rows); on top, one block of at most ``max_block_bytes`` (default 64 MB): a
frequency block (:meth:`MapGeometry.bytes_per_frequency` a frequency) or a time-domain
block (:meth:`MapGeometry.bytes_per_receiver` a receiver). Paper case study (3,422 nodes,
1080 frequencies, 893 table distances): table 15 MB, force and map spectra 51 MB.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt
from scipy import fft as sp_fft
from scipy.interpolate import CubicSpline

from roadvib import _checks
from roadvib.ground.moving import (
    GreenFunction,
    band_rolloff,
    distance_grid,
    distribute_forces,
    green_table,
    to_time_domain,
)
from roadvib.ground.site import (
    fit_problems,
    geometry_of_loads,
    load_table,
    propagator_key,
    require_fit,
    save_table,
)
from roadvib.motion import GroundMotion

if TYPE_CHECKING:
    from roadvib.loads import MovingLoads

__all__ = [
    "MAP_BLOCK_BYTES",
    "MAP_FORMAT",
    "MapGeometry",
    "MapMotion",
    "MapTable",
    "build_map_table",
    "default_map_y",
    "map_geometry",
    "map_response",
]

log = logging.getLogger(__name__)
_Real = npt.NDArray[np.float64]
_Complex = npt.NDArray[np.complex128]
_Index = npt.NDArray[np.intp]
_Progress = Callable[[int, int], object] | None  #: ``progress(done, total)``
#: What ``reception`` gives per receiver of a block: name -> numbers (n_receivers,).
_Reception = Callable[[GroundMotion], Mapping[str, npt.ArrayLike]]

#: Memory bound of one frequency block and of one time-domain block [B].
MAP_BLOCK_BYTES = 64e6
#: Version of the saved map-table format (:meth:`MapTable.save`).
MAP_FORMAT = "roadvib-map-table/1"
#: Path points whose force histories are transformed at once [-].
POINTS_PER_GROUP = 256
#: Band analysis length of :func:`roadvib.reception.assessment.band_levels` [s] (memory estimate).
BAND_RECORD = 20.0


def default_map_y(near: float = 2.0, far: float = 30.0, spacing: float = 1.0) -> _Real:
    """Rows of the default map: y = ±near ... ±far every ``spacing`` [m], ascending.

    Measured from the road axis (y = 0); 58 rows by default (2 to 30 m on both sides).
    """
    near = _checks.positive("near", near, "m")
    far = _checks.positive("far", far, "m")
    spacing = _checks.positive("spacing", spacing, "m")
    if far < near:
        raise ValueError(f"far must be >= near ({near:g} m), got {far:g} m")
    side = near + spacing * np.arange(math.floor((far - near) / spacing + 1e-9) + 1)
    rows: _Real = np.concatenate([-side[::-1], side])
    return rows


@dataclass(frozen=True, eq=False)
class MapGeometry:
    """Everything of a map but its Green's table: grids, kinematics, kernel layout.

    Attributes
    ----------
    propagator : Propagator or str
        The ground model (its description once loaded from a file).
    x : ndarray, shape (n_x,)
        Grid nodes along the road [m]: ``path_x[0] + (first_index + k stride) path_spacing``.
    y : ndarray, shape (n_y,)
        Grid rows across the road [m], ascending.
    wheel_lines : ndarray, shape (n_lines,)
        Lateral positions of the load lines [m].
    speed, dt : float
        Vehicle speed [m/s] and time step of the loads [s].
    n_time_max : int
        Most load samples the padding allows.
    path_x : ndarray, shape (n_points,)
        Path points [m] (the spacing rule of :mod:`roadvib.ground.moving`).
    path_spacing : float
        Their spacing Δx [m].
    stride : int
        Map spacing in path spacings, s [-].
    first_index : int
        Path-lattice index of x[0] (negative when the map starts before the path) [-].
    n_fft : int
        Time FFT length [-].
    frequencies : ndarray, shape (n_freq,)
        Propagated frequencies [Hz].
    frequency_max, pad_time : float
        Highest frequency [Hz] and zero padding [s].
    offsets : ndarray, shape (n_dy,)
        Distinct lateral offsets |y - y_l| of rows from lines [m].
    row_offsets : ndarray of int, shape (n_y, n_lines)
        Index into ``offsets`` of each row's offset from each line.
    nodes : ndarray, shape (n_nodes,)
        Distances at which ``green_zz`` is evaluated [m] (a grid, or every kernel distance).
    node_index : ndarray of int, shape (n_dy, J + 1), or None
        With every kernel distance evaluated: the node of hypot(j Δx, offsets[d]).
    """

    propagator: object
    x: _Real
    y: _Real
    wheel_lines: _Real
    speed: float
    dt: float
    n_time_max: int
    path_x: _Real
    path_spacing: float
    stride: int
    first_index: int
    n_fft: int
    frequencies: _Real
    frequency_max: float
    pad_time: float
    offsets: _Real
    row_offsets: _Index
    nodes: _Real
    node_index: _Index | None

    @property
    def spacing(self) -> float:
        """Map spacing along the road, stride × Δx [m]."""
        return self.stride * self.path_spacing

    @property
    def offset_range(self) -> tuple[int, int]:
        """Smallest and largest path offset j = i - p of the kernel [-]."""
        lo = self.first_index - (self.path_x.size - 1)
        return lo, self.first_index + (self.x.size - 1) * self.stride

    @property
    def max_offset(self) -> int:
        """J = max |j| [-]."""
        return max(abs(v) for v in self.offset_range)

    @property
    def fft_length(self) -> int:
        """x-period N = s M of the convolution, >= (n_x - 1) s + n_points [-]."""
        lo, hi = self.offset_range
        return self.stride * int(sp_fft.next_fast_len(math.ceil((hi - lo + 1) / self.stride)))

    @property
    def signatures(self) -> tuple[_Index, _Index]:
        """Distinct rows (their offset indices, (n_sig, n_lines)) and each row's one."""
        sig, row_sig = np.unique(self.row_offsets, axis=0, return_inverse=True)
        return sig, row_sig.reshape(-1)

    @property
    def table_bytes(self) -> int:
        """Memory of the prepared table [B] (complex128 nodes × frequencies, and the
        node index with exact distances)."""
        index = 0 if self.node_index is None else self.node_index.nbytes
        return int(16 * self.nodes.size * self.frequencies.size + index)

    def bytes_per_frequency(self) -> int:
        """Peak working memory of one frequency in a block [B]: the kernels' x-transforms
        (n_dy N) and the larger of the kernel stage (the interpolated kernels and the
        spline, n_dy (J + 1) + 10 n_nodes) and the product stage (the lines' transforms, a
        product and a sum, (n_lines + 2) N, and the folded rows, n_sig M)."""
        n_dy, n_sig = self.offsets.size, self.signatures[0].shape[0]
        n = self.fft_length
        kernel_stage = n_dy * (self.max_offset + 1) + 10 * self.nodes.size
        product_stage = (self.wheel_lines.size + 2) * n + n_sig * (n // self.stride)
        return int(16 * (n_dy * n + max(kernel_stage, product_stage)))

    def bytes_per_receiver(self) -> int:
        """Working memory of one receiver in a time-domain block [B]: its spectra, the
        inverse transforms (displacement, velocity, acceleration: 32 n_fft) and a 20 s
        band analysis (:func:`roadvib.reception.assessment.band_levels`: padded record, its
        spectrum and power, 28 n_band)."""
        n_band = max(self.n_time_max, round(BAND_RECORD / self.dt))
        return int(32 * self.n_fft + 28 * n_band + 48 * self.frequencies.size)

    def blocks(self, max_block_bytes: float) -> tuple[int, int, int]:
        """Frequencies per frequency block, receivers per time-domain block (each within
        ``max_block_bytes`` [B], at least 1) and the larger block's memory [B]."""
        n_freq, n_rec = self.frequencies.size, self.signatures[0].shape[0] * self.x.size
        per_freq = max(1, int(max_block_bytes // self.bytes_per_frequency()))
        per_rec = max(1, int(max_block_bytes // self.bytes_per_receiver()))
        peak = max(
            min(per_freq, n_freq) * self.bytes_per_frequency(),
            min(per_rec, n_rec) * self.bytes_per_receiver(),
        )
        return per_freq, per_rec, peak

    @property
    def fixed_bytes(self) -> int:
        """Memory held through a response besides one block [B]: the table, the force
        spectra of the path points (16 n_points n_freq per line) and the map's spectra
        (16 n_sig n_x n_freq)."""
        n_sig = self.signatures[0].shape[0]
        per_freq = self.path_x.size * self.wheel_lines.size + n_sig * self.x.size
        return int(self.table_bytes + 16 * per_freq * self.frequencies.size)


def _check_map_inputs(
    x_range: Sequence[float], y: npt.ArrayLike | None, spacing: float
) -> tuple[float, float, _Real, float]:
    x0, x1 = (float(v) for v in _checks.finite("x_range", x_range, "m"))
    if not x1 >= x0:
        raise ValueError(f"x_range must be (low, high) [m], got ({x0:g}, {x1:g})")
    y = default_map_y() if y is None else np.asarray(_checks.finite("y", y, "m"), dtype=float)
    if y.ndim != 1 or y.size == 0:
        raise ValueError(f"y must be a 1-D array of rows [m], got shape {y.shape}")
    y = np.unique(y)
    return x0, x1, y, _checks.positive("spacing", spacing, "m")


def _representatives(
    x0: float, x1: float, y: _Real, lines: _Real, loads_x: tuple[float, float]
) -> _Real:
    """Receivers with the grid's smallest and largest path distances [m]: every corner
    and, at the x nearest the loads, the row nearest each wheel line."""
    rows = {y[0], y[-1]}
    rows.update(float(y[np.argmin(np.abs(y - line))]) for line in lines)
    cols = {x0, x1, float(np.clip(loads_x[0], x0, x1)), float(np.clip(loads_x[1], x0, x1))}
    return np.array([[cx, ry] for cx in sorted(cols) for ry in sorted(rows)])


#: What a map takes from the site geometry of its extreme receivers.
_FROM_SITE: tuple[str, ...] = (
    "wheel_lines",
    "speed",
    "dt",
    "n_time_max",
    "path_x",
    "n_fft",
    "frequencies",
)
_FROM_SITE += ("frequency_max", "pad_time")


def map_geometry(
    propagator: object,
    loads: MovingLoads,
    *,
    x_range: Sequence[float],
    y: npt.ArrayLike | None = None,
    spacing: float = 1.0,
    frequency_max: float = 100.0,
    path_spacing: float | None = None,
    points_per_wavelength: float = 10.0,
    pad_time: float | None = None,
    exact_distances: bool = False,
) -> MapGeometry:
    """The geometry of the map of ``loads`` (cheap): grids, kernel layout, table nodes.

    Parameters are those of :func:`map_response`. The path grid, spacing, padding and
    frequencies are those of :func:`roadvib.ground.site.geometry_of_loads` for the map's
    extreme receivers, i.e. of a direct response on all its nodes with these options.
    """
    x0, x1, y, spacing = _check_map_inputs(x_range, y, spacing)
    loads_x = (float(loads.position.min()), float(loads.position.max()))
    lines = np.asarray(loads.wheel_lines, dtype=float)
    site = geometry_of_loads(
        propagator,
        loads,
        _representatives(x0, x1, y, lines, loads_x),
        frequency_max,
        path_spacing=path_spacing,
        points_per_wavelength=points_per_wavelength,
        pad_time=pad_time,
        exact_distances=exact_distances,
    )
    dx, p0 = site.path_spacing, float(site.path_x[0])
    stride = max(1, round(spacing / dx))
    first = math.ceil((x0 - p0) / dx - 1e-9)
    n_x = math.floor(((x1 - p0) / dx - first) / stride + 1e-9) + 1
    if n_x < 1:
        raise ValueError(
            f"x_range ({x0:g}, {x1:g}) m holds no node of the path lattice (spacing "
            f"{dx:.4g} m): widen it"
        )
    x = p0 + dx * (first + stride * np.arange(n_x))
    # numpy's stub takes np.round of an abs (a dtype it does not know) for float16
    lateral: _Real = np.round(np.abs(y[:, None] - site.wheel_lines[None, :]), 9)  # type: ignore[assignment]
    offsets, row_offsets = np.unique(lateral, return_inverse=True)
    row_offsets = row_offsets.reshape(lateral.shape)
    lo, hi = first - (site.path_x.size - 1), first + (n_x - 1) * stride
    distances = np.hypot(dx * np.arange(max(abs(lo), abs(hi)) + 1)[None, :], offsets[:, None])
    uniq, inverse = np.unique(np.round(distances, 9), return_inverse=True)
    node_index: _Index | None
    nodes, node_index = uniq, inverse.reshape(distances.shape)
    if site.shortest_wavelength is not None:  # the grid, where it is the smaller
        grid = distance_grid(float(uniq[0]), float(uniq[-1]), site.shortest_wavelength)
        if grid.size < uniq.size:
            nodes, node_index = np.unique(np.round(grid, 9)), None
    return MapGeometry(
        propagator=propagator,
        x=x,
        y=y,
        **{k: getattr(site, k) for k in _FROM_SITE},
        path_spacing=dx,
        stride=int(stride),
        first_index=int(first),
        offsets=offsets,
        row_offsets=row_offsets,
        nodes=nodes,
        node_index=node_index,
    )


@dataclass(frozen=True, eq=False)
class MapMotion:
    """The map of one pass: the reception's numbers at every grid node.

    Attributes
    ----------
    x : ndarray, shape (n_x,)
        Grid nodes along the road [m].
    y : ndarray, shape (n_y,)
        Grid rows across the road [m] (from the road axis).
    values : dict of str -> ndarray, shape (n_y, n_x)
        What ``reception`` gave per receiver, e.g. ``ppv_m_s`` [m/s] and
        ``building_band_level_db`` [dB re 1e-9 m/s]
        (:func:`roadvib.reception.assessment.map_metrics`).
    histories : GroundMotion or None
        The motion at the nodes nearest the ``history_points`` asked for, up positive.
    metadata : dict
        Spacings, padding, frequency blocks, memory [B] (table and peak block).
    """

    x: _Real
    y: _Real
    values: dict[str, _Real]
    histories: GroundMotion | None
    metadata: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, name: str) -> _Real:
        """``values[name]``, shape (n_y, n_x)."""
        return self.values[name]

    @property
    def receivers(self) -> _Real:
        """Grid nodes (x, y), shape (n_y, n_x, 2) [m]."""
        xx, yy = np.meshgrid(self.x, self.y)
        nodes: _Real = np.stack([xx, yy], axis=-1)
        return nodes


@dataclass(eq=False)
class MapTable:
    """A map's prepared Green's table: ``green_zz`` on the distance nodes, roll-off applied.

    Attributes
    ----------
    geometry : MapGeometry
        Grids, kinematics, kernel layout.
    green : ndarray, complex, shape (n_nodes, n_freq)
        ``green_zz`` [m/N] at ``geometry.nodes``, band roll-off applied.
    meta : dict
        How it was made (propagator, spacings, padding).
    """

    geometry: MapGeometry
    green: _Complex
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def nbytes(self) -> int:
        """Memory of the table [B] (:attr:`MapGeometry.table_bytes`)."""
        index = self.geometry.node_index
        return int(self.green.nbytes + (0 if index is None else index.nbytes))

    def fit_problems(self, loads: MovingLoads) -> list[str]:
        """What keeps ``loads`` from this table (empty when they fit), with both values."""
        return fit_problems(self.geometry, loads, "map")

    def spectra(self, loads: MovingLoads, *, max_block_bytes: float = MAP_BLOCK_BYTES) -> _Complex:
        """Displacement spectra of the distinct rows, along the force (down positive),
        shape (n_sig, n_x, n_freq) [m·s] (:attr:`MapGeometry.signatures` maps rows to them).
        """
        g = self.geometry
        sig, _ = g.signatures
        n, m = g.fft_length, g.fft_length // g.stride
        lines = _line_spectra(loads, g)
        n_keep = g.frequencies.size
        per_block = g.blocks(max_block_bytes)[0]
        out = np.empty((sig.shape[0], g.x.size, n_keep), dtype=complex)
        # one kernel buffer for every block (fresh pages cost more than the copies)
        buffer = np.empty(g.offsets.size * n * min(per_block, n_keep), dtype=complex)
        for f0 in range(0, n_keep, per_block):
            f1 = min(f0 + per_block, n_keep)
            kernels = _kernel_transforms(self, f0, f1, buffer)  # (n_dy, N, nb)
            q_x = [(k, sp_fft.fft(q[:, f0:f1], n=n, axis=0, workers=-1)) for k, q in lines]
            folded = np.empty((sig.shape[0], m, f1 - f0), dtype=complex)
            for row, offsets in enumerate(sig):  # distinct rows: Σ_l K(offset_l) Q_l
                total = None
                for line, q in q_x:
                    term = kernels[offsets[line]] * q
                    total = term if total is None else np.add(total, term, out=total)
                # outputs at multiples of the stride: fold the spectrum onto M bins
                # every distinct row has a loaded line, so a total
                folded[row] = total.reshape(g.stride, m, f1 - f0).sum(axis=0)  # type: ignore[union-attr]
            del kernels
            u_x = sp_fft.ifft(folded, axis=1, overwrite_x=True, workers=-1)
            out[:, :, f0:f1] = u_x[:, : g.x.size, :] / g.stride
        return out

    def response(
        self,
        loads: MovingLoads,
        *,
        reception: _Reception,
        history_points: npt.ArrayLike = (),
        max_block_bytes: float = MAP_BLOCK_BYTES,
    ) -> MapMotion:
        """The map of ``loads``: ``reception``'s numbers at every node, and histories.

        Parameters are those of :func:`map_response`.

        Raises
        ------
        ValueError
            Loads that do not fit (:meth:`fit_problems`).
        """
        require_fit(self.geometry, loads, "map")
        g = self.geometry
        history_nodes = _history_nodes(g, history_points)
        spectra = self.spectra(loads, max_block_bytes=max_block_bytes)
        values, histories = _reduce(g, spectra, loads, reception, history_nodes, max_block_bytes)
        per_block, _, block_bytes = g.blocks(max_block_bytes)
        meta = {
            **self.meta,
            "map_spacing": g.spacing,
            "stride": g.stride,
            "n_receivers": g.x.size * g.y.size,
            "distinct_rows": int(spectra.shape[0]),
            "fft_length": g.fft_length,
            "table_bytes": self.nbytes,
            "frequencies_per_block": per_block,
            "block_bytes": block_bytes,
            "spectra_bytes": int(spectra.nbytes),
            "fixed_bytes": g.fixed_bytes,
        }
        return MapMotion(g.x, g.y, values, histories, meta)

    # -- persistence -------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write the table to ``path`` (``.npz``; about :attr:`nbytes` on disk). The
        propagator is kept as its description: a loaded table answers without it."""
        g = self.geometry
        header = {
            "format": MAP_FORMAT,
            "propagator": propagator_key(g.propagator),
            "meta": self.meta,
            **{k: getattr(g, k) for k in _SCALARS},
        }
        arrays = {k: getattr(g, k) for k in _ARRAYS}
        if g.node_index is not None:
            arrays["node_index"] = g.node_index
        return save_table(path, header, {"green": self.green, **arrays})

    @classmethod
    def load(cls, path: str | Path) -> MapTable:
        """A table written by :meth:`save`."""
        header, data = load_table(path, MAP_FORMAT, "map table")
        geometry = MapGeometry(
            propagator=header["propagator"],
            node_index=data.get("node_index"),
            **{k: header[k] for k in _SCALARS},
            # the arrays go to the array fields (_ARRAYS) only; mypy matches them to every field
            **{k: data[k] for k in _ARRAYS},  # type: ignore[arg-type]
        )
        return cls(geometry, data["green"], header["meta"])


#: The geometry's numbers and arrays in a saved table.
_SCALARS: tuple[str, ...] = (
    "speed",
    "dt",
    "n_time_max",
    "path_spacing",
    "stride",
    "first_index",
    "n_fft",
)
_SCALARS += ("frequency_max", "pad_time")
_ARRAYS = ("x", "y", "wheel_lines", "path_x", "frequencies", "offsets", "row_offsets", "nodes")


def build_map_table(geometry: MapGeometry, *, progress: _Progress = None) -> MapTable:
    """Evaluate ``green_zz`` on the geometry's distance nodes (the expensive part).

    ``progress(done, total)`` is called while the Green's functions are evaluated.
    Memory: :attr:`MapGeometry.table_bytes`.
    """
    g = geometry
    # a geometry's propagator is a ground model but for a loaded table's (its description,
    # never built again: a loaded table holds its Green's functions)
    ground: GreenFunction = g.propagator  # type: ignore[assignment]
    green, _ = green_table(ground, g.nodes, g.frequencies, progress=progress)
    green = green * band_rolloff(g.frequencies, g.frequency_max)[None, :]
    log.info(
        "map table: %d distances (%.3g to %.3g m) x %d frequencies, %.1f MB",
        g.nodes.size,
        g.nodes[0],
        g.nodes[-1],
        g.frequencies.size,
        green.nbytes / 1e6,
    )
    meta = {
        "propagator": propagator_key(g.propagator),
        "path_spacing": g.path_spacing,
        "path_x0": float(g.path_x[0]),
        "frequency_max": g.frequency_max,
        "pad_time": g.pad_time,
        "n_path_points": int(g.path_x.size),
        "wheel_lines": g.wheel_lines.tolist(),
        "exact_distances": g.node_index is not None,
    }
    return MapTable(g, green, meta)


def _line_spectra(loads: MovingLoads, g: MapGeometry) -> list[tuple[int, _Complex]]:
    """Per loaded wheel line: its index and the path points' force spectra
    (n_points, n_freq) [N·s] (:func:`distribute_forces` on the line, rfft over time)."""
    offset = np.broadcast_to(np.asarray(loads.track_offset, dtype=float), (loads.n_rows,))
    out = []
    for line, y_line in enumerate(g.wheel_lines):
        on_line = np.abs(offset - y_line) < 1e-9
        if not np.any(on_line):
            continue
        forces = distribute_forces(
            loads.position[on_line],
            loads.force[on_line],
            float(g.path_x[0]),
            g.path_spacing,
            g.path_x.size,
        )
        q_hat = np.empty((g.path_x.size, g.frequencies.size), dtype=complex)
        for p0 in range(0, g.path_x.size, POINTS_PER_GROUP):  # bounded transients
            p1 = min(p0 + POINTS_PER_GROUP, g.path_x.size)
            spectrum = sp_fft.rfft(forces.dense(p0, p1), n=g.n_fft, axis=1, workers=-1)
            q_hat[p0:p1] = spectrum[:, : g.frequencies.size]
        out.append((line, q_hat))
    return out


def _kernel_transforms(table: MapTable, f0: int, f1: int, buffer: _Complex) -> _Complex:
    """x-transforms of the kernels G(|j| Δx, offset, f) of frequencies f0:f1, each path
    offset j at position (j - first_index) mod N, shape (n_dy, N, f1 - f0), made in
    ``buffer`` (complex, at least that size)."""
    g = table.geometry
    n_dy, j_max, n = g.offsets.size, g.max_offset, g.fft_length
    if g.node_index is None:
        distances = np.hypot(g.path_spacing * np.arange(j_max + 1)[None, :], g.offsets[:, None])
        spline = CubicSpline(g.nodes, table.green[:, f0:f1], axis=0)
        values = spline(distances.ravel()).reshape(n_dy, j_max + 1, f1 - f0)
        del spline
    else:
        values = table.green[g.node_index, f0:f1]  # (n_dy, J + 1, nb)
    lo, hi = g.offset_range
    kernel = buffer[: n_dy * n * (f1 - f0)].reshape(n_dy, n, f1 - f0)
    # j = first_index ... hi at positions 0.., j = lo ... first_index - 1 at the period's end
    _place(kernel, 0, values, g.first_index, hi)
    kernel[:, hi - g.first_index + 1 : n - (g.first_index - lo)] = 0.0
    _place(kernel, n - (g.first_index - lo), values, lo, g.first_index - 1)
    transforms: _Complex = sp_fft.fft(kernel, axis=1, overwrite_x=True, workers=-1)
    return transforms


def _place(kernel: _Complex, start: int, values: _Complex, j_lo: int, j_hi: int) -> None:
    """kernel[:, start + (j - j_lo)] = values[:, |j|] for j = j_lo ... j_hi, by slices."""
    if j_hi < j_lo:
        return
    if j_lo < 0:  # the negative offsets, |j| descending
        stop = min(j_hi, -1)
        count = stop - j_lo + 1
        kernel[:, start : start + count] = values[:, -stop : -j_lo + 1][:, ::-1]
        start, j_lo = start + count, 0
    if j_hi >= j_lo:
        kernel[:, start : start + j_hi - j_lo + 1] = values[:, j_lo : j_hi + 1]


def _history_nodes(g: MapGeometry, points: npt.ArrayLike) -> _Index:
    """Row and column of the node nearest each (x, y) point, shape (n, 2) [-]."""
    pts = np.asarray(_checks.finite("history_points", points, "m"), dtype=float).reshape(-1, 2)
    iy = np.abs(pts[:, 1][:, None] - g.y[None, :]).argmin(axis=1)
    ix = np.abs(pts[:, 0][:, None] - g.x[None, :]).argmin(axis=1)
    return np.column_stack([iy, ix])


def _reduce(
    g: MapGeometry,
    spectra: _Complex,
    loads: MovingLoads,
    reception: _Reception,
    history_nodes: _Index,
    max_block_bytes: float,
) -> tuple[dict[str, _Real], GroundMotion | None]:
    """Time histories of the distinct receivers block by block, reduced by ``reception``:
    the (n_y, n_x) arrays of its numbers, and the motion at the history nodes."""
    sig, row_sig = g.signatures
    rep_row = np.array([np.flatnonzero(row_sig == s)[0] for s in range(sig.shape[0])])
    flat = spectra.reshape(-1, spectra.shape[-1])  # distinct receiver r = s * n_x + k
    xx = np.tile(g.x, sig.shape[0])
    yy = np.repeat(g.y[rep_row], g.x.size)
    wanted = row_sig[history_nodes[:, 0]] * g.x.size + history_nodes[:, 1]
    kept = {}
    values: dict[str, np.ndarray] = {}
    per_block = g.blocks(max_block_bytes)[1]
    for a in range(0, flat.shape[0], per_block):
        b = min(a + per_block, flat.shape[0])
        disp, vel, acc = to_time_domain(flat[a:b], g.frequencies, g.n_fft, loads.n_time)
        motion = GroundMotion(loads.time, np.column_stack([xx[a:b], yy[a:b]]), disp, vel, acc)
        for name, value in reception(motion).items():
            value = np.asarray(value, dtype=float)
            if value.shape != (b - a,):
                raise ValueError(
                    f"reception must give one number per receiver; {name!r} has shape "
                    f"{value.shape} for {b - a} receivers"
                )
            values.setdefault(name, np.empty(flat.shape[0]))[a:b] = value
        for r in wanted[(wanted >= a) & (wanted < b)]:
            kept[int(r)] = (disp[r - a].copy(), vel[r - a].copy(), acc[r - a].copy())
    grid = {k: v.reshape(sig.shape[0], g.x.size)[row_sig] for k, v in values.items()}
    if not wanted.size:
        return grid, None
    rows = [kept[int(r)] for r in wanted]
    histories = GroundMotion(
        loads.time,
        np.column_stack([g.x[history_nodes[:, 1]], g.y[history_nodes[:, 0]]]),
        np.array([r[0] for r in rows]),
        np.array([r[1] for r in rows]),
        np.array([r[2] for r in rows]),
        {"step": "vibration_map"},
        tuple(f"x={g.x[ix]:.3f} m, y={g.y[iy]:g} m" for iy, ix in history_nodes),
        processing=({"step": "vibration_map", "path_spacing": g.path_spacing},),
    )
    return grid, histories


def map_response(
    propagator: object,
    loads: MovingLoads,
    *,
    x_range: Sequence[float],
    reception: _Reception,
    y: npt.ArrayLike | None = None,
    spacing: float = 1.0,
    frequency_max: float = 100.0,
    history_points: npt.ArrayLike = (),
    path_spacing: float | None = None,
    points_per_wavelength: float = 10.0,
    pad_time: float | None = None,
    taper_time: float | None = None,
    exact_distances: bool = False,
    max_block_bytes: float = MAP_BLOCK_BYTES,
    progress: _Progress = None,
) -> MapMotion:
    """The vibration map of a pass: ``reception``'s numbers on a plan grid of receivers.

    Builds the map's geometry and table (:func:`map_geometry`, :func:`build_map_table`)
    and answers with :meth:`MapTable.response`: a table kept from here answers any loads
    with the same kinematics (speed, sampling, path, wheel lines) in the map's time alone.

    Parameters
    ----------
    propagator : Propagator
        Any object with ``green_zz(distance, frequency)`` [m/N].
    loads : roadvib.loads.MovingLoads
        The pass: positions [m], contact forces [N] (pressing down positive), wheel lines.
    x_range : (float, float)
        Extent of the map along the road [m]; nodes on the path lattice inside it.
    reception : callable
        ``reception(motion) -> {name: array (n_receivers,)}`` on blocks of the map's
        :class:`GroundMotion`, e.g. :func:`roadvib.reception.assessment.map_metrics`.
    y : array_like, optional
        Rows across the road [m], none on a wheel line; default :func:`default_map_y`
        (±2 to ±30 m every 1 m).
    spacing : float
        Wanted node spacing along the road [m]; the map uses the nearest whole multiple
        of the path spacing (``metadata['map_spacing']``).
    frequency_max : float
        Highest frequency propagated [Hz] (at most the loads' Nyquist frequency).
    history_points : array_like, shape (n, 2), optional
        Points (x, y) [m] whose time histories are kept (at their nearest nodes).
    path_spacing, points_per_wavelength, pad_time, taper_time, exact_distances
        As for :func:`roadvib.ground.site.moving_load_response` (``exact_distances``:
        every kernel distance evaluated, for small maps).
    max_block_bytes : float
        Memory bound of one frequency block and of one time-domain block [B].
    progress : callable, optional
        ``progress(done, total)`` while the Green's functions are evaluated.

    Returns
    -------
    MapMotion
        ``values`` (n_y, n_x) per name of ``reception``, ``histories`` (up positive).
    """
    from roadvib.loads import MovingLoads, hann_taper

    if not isinstance(loads, MovingLoads):
        raise TypeError(f"loads must be a MovingLoads, got {type(loads).__name__}")
    if taper_time is not None:
        loads = hann_taper(loads, taper_time)
    geometry = map_geometry(
        propagator,
        loads,
        x_range=x_range,
        y=y,
        spacing=spacing,
        frequency_max=frequency_max,
        path_spacing=path_spacing,
        points_per_wavelength=points_per_wavelength,
        pad_time=pad_time,
        exact_distances=exact_distances,
    )
    table = build_map_table(geometry, progress=progress)
    return table.response(
        loads, reception=reception, history_points=history_points, max_block_bytes=max_block_bytes
    )
