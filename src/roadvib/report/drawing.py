"""Drawing tools of the report's figures: matplotlib on Agg, plain log tick labels, a
legend below the axes, and the PNG of a figure cropped from one draw.

Drawing is the report's cost, so each figure is rendered once, and a time history longer
than :data:`DRAWN_POINTS` is drawn through :func:`decimate_for_drawing` (the minimum and
maximum of each of ~1000 stretches, finer than a pixel of the axes: the drawn line looks
the same and keeps its peaks). The saved arrays are not touched. The decimation and the
lines themselves are :mod:`roadvib.interop.drawing`'s, shared with the result types'
``.plot``; they are named here too.
"""

from __future__ import annotations

import io
import math
import struct
import zlib
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from roadvib.interop.drawing import DRAWN_POINTS, decimate_for_drawing

__all__ = [
    "DRAWN_POINTS",
    "decimate_for_drawing",
    "legend_below",
    "plain_log_formatter",
    "plain_log_ticks",
    "png_bytes",
    "pyplot",
    "render_png",
]


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the Agg backend (files only, no display)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


_SUPERSCRIPT = str.maketrans(
    "-0123456789", "\u207b\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076\u2077\u2078\u2079"
)


def plain_log_formatter(*, minor: bool = False) -> Any:
    """A tick formatter for log axes that writes plain text: ``0.5``, ``20``, ``300`` in
    [1e-3, 1e5), ``10⁻⁷`` or ``2×10⁻⁷`` beyond. matplotlib's default writes every log
    label as mathtext, whose parser costs ~0.4 s to build in each process and a layout
    pass per label; the labels read the same. ``minor``: the formatter of the minor ticks
    (labelled, as by default, only where the axis spans about a decade or less)."""
    from matplotlib.ticker import LogFormatter

    class PlainLogFormatter(LogFormatter):
        def _num_to_string(self, x: float, vmin: float, vmax: float) -> str:
            if 1e-3 <= abs(x) < 1e5:
                return f"{x:.6g}"
            mantissa, exponent = f"{x:.0e}".split("e")
            power = "10" + str(int(exponent)).translate(_SUPERSCRIPT)
            return power if mantissa in ("1", "-1") else f"{mantissa}\u00d7{power}"

    return PlainLogFormatter(10, labelOnlyBase=not minor)


def plain_log_ticks(ax: Any) -> None:
    """Plain-text tick labels on the log axes of ``ax`` (:func:`plain_log_formatter`)."""
    for axis in (ax.xaxis, ax.yaxis):
        if axis.get_scale() == "log":
            axis.set_major_formatter(plain_log_formatter())
            axis.set_minor_formatter(plain_log_formatter(minor=True))


def render_png(fig: Any) -> tuple[bytes, Any]:
    """The figure as PNG bytes, cropped as ``savefig(bbox_inches="tight")`` crops it, from
    one Agg draw; and the crop's box [inch] (from the figure's lower left), to save SVG with.

    The drawn canvas is cropped to what is drawn on it (the pixels that differ from the
    figure's face colour) padded by ``savefig.pad_inches``, padding past the canvas's edge
    taking the face colour, as savefig's does; this spares matplotlib's second layout pass
    for the tight box. A drawing that reaches the canvas's edge may have been cut by it: it
    is saved through ``savefig(bbox_inches="tight")`` instead, which draws what lies there.
    """
    import matplotlib
    from matplotlib.colors import to_rgba
    from matplotlib.transforms import Bbox

    fig.canvas.draw()
    rgba = np.asarray(fig.canvas.buffer_rgba())
    height, width = rgba.shape[:2]
    face = np.round(np.multiply(to_rgba(fig.get_facecolor()), 255)).astype(np.uint8)
    drawn = np.any(rgba != face, axis=2)
    rows, columns = np.flatnonzero(drawn.any(axis=1)), np.flatnonzero(drawn.any(axis=0))
    pad_inches = matplotlib.rcParams["savefig.pad_inches"]
    # free pixels between the drawing and each edge of the canvas ([0]: nothing is drawn)
    margins = [0]
    if rows.size:
        margins = [rows[0], columns[0], height - 1 - rows[-1], width - 1 - columns[-1]]
    if min(margins) == 0:  # nothing drawn, or drawn up to an edge: maybe cut by it
        bbox = fig.get_tightbbox(fig.canvas.get_renderer()).padded(pad_inches)
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png", dpi=fig.dpi, bbox_inches=bbox)
        return buffer.getvalue(), bbox
    pad = round(pad_inches * fig.dpi)
    top, bottom = rows[0] - pad, rows[-1] + 1 + pad  # rows of the canvas, from its top
    left, right = columns[0] - pad, columns[-1] + 1 + pad
    image = np.empty((bottom - top, right - left, 4), np.uint8)
    image[:] = face
    r0, r1, c0, c1 = max(top, 0), min(bottom, height), max(left, 0), min(right, width)
    image[r0 - top : r1 - top, c0 - left : c1 - left] = rgba[r0:r1, c0:c1]
    if image[..., 3].min() == 255:
        image = image[..., :3]  # opaque (the default white figure): RGB is a quarter smaller
    bbox = Bbox(np.array([[left, height - bottom], [right, height - top]]) / fig.dpi)
    return png_bytes(image, fig.dpi), bbox


def legend_below(ax: Any, handles: Sequence[Any], *, fontsize: float = 8) -> Any:
    """A legend of ``handles`` centred below ``ax``, under its x tick labels and label
    (0.08 in clear of them), in as many columns as the figure's width holds; ``tight_layout``
    then leaves room for it. Returns the legend."""
    from matplotlib.transforms import ScaledTranslation

    fig = ax.figure
    renderer = fig.canvas.get_renderer()
    under = ax.xaxis.get_tightbbox(renderer)
    box = ax.get_window_extent(renderer)
    drop = 0.08 + (max(box.y0 - under.y0, 0.0) / fig.dpi if under is not None else 0.3)
    longest = max(len(h.get_label()) for h in handles)
    column = 0.55 + longest * fontsize * 0.55 / 72  # a column [inch]: the mark and its text
    most = max(1, min(len(handles), int(0.95 * fig.get_figwidth() // column)))
    columns = math.ceil(len(handles) / math.ceil(len(handles) / most))  # rows evenly filled
    return ax.legend(
        handles=handles,
        fontsize=fontsize,
        loc="upper center",
        ncol=columns,
        bbox_to_anchor=(0.5, 0.0),
        bbox_transform=ax.transAxes + ScaledTranslation(0, -drop, fig.dpi_scale_trans),
        borderaxespad=0,
        frameon=False,
    )


def png_bytes(image: npt.NDArray[np.uint8], dpi: float) -> bytes:
    """``image`` (rows × columns × RGB or RGBA, uint8) as PNG bytes, at ``dpi`` [1/inch].

    Rows unfiltered (filter type 0) and zlib's default level: on the report's figures (flat
    colours, thin lines) the files are 5 % smaller than Pillow's PNG, written in 60 % of its
    time (its adaptive row filters cost more than they save here).
    """
    height, width, channels = image.shape
    rows = np.concatenate([np.zeros((height, 1), np.uint8), image.reshape(height, -1)], axis=1)
    per_metre = round(dpi / 0.0254)

    def chunk(kind: bytes, data: bytes) -> bytes:
        return (
            struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
        )

    colour_type = {3: 2, 4: 6}[channels]  # RGB, RGBA
    return b"".join(
        [
            b"\x89PNG\r\n\x1a\n",
            chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, colour_type, 0, 0, 0)),
            chunk(b"pHYs", struct.pack(">IIB", per_metre, per_metre, 1)),
            chunk(b"IDAT", zlib.compress(rows.tobytes(), 6)),
            chunk(b"IEND", b""),
        ]
    )
