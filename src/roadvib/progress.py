"""Progress bars: one helper for the whole project (cases of a run, cases of a sweep, time
steps of a finite-element model). A bar shows on a terminal only, never in logs or CI, and
says the remaining time (tqdm)."""

from __future__ import annotations

import sys
from collections.abc import Iterable
from typing import Any

__all__ = ["bar", "showing"]


def showing(enabled: bool | None = None) -> bool:
    """Whether to show a bar: as ``enabled`` says, or by default (None) when stderr is a
    terminal."""
    return sys.stderr.isatty() if enabled is None else bool(enabled)


def bar(
    iterable: Iterable[Any] | None = None,
    *,
    total: float | None = None,
    description: str = "",
    unit: str = "it",
    enabled: bool | None = None,
) -> Any:
    """A tqdm bar over ``iterable`` (or ``total`` updates), disabled unless :func:`showing`;
    a disabled bar costs nothing and its ``update``/``close`` do nothing. Returns a
    ``tqdm.tqdm`` (``Any`` to the type checker: tqdm ships no type information)."""
    from tqdm.auto import tqdm

    return tqdm(
        iterable,
        total=total,
        desc=description,
        unit=unit,
        file=sys.stderr,
        disable=not showing(enabled),
        leave=False,
    )
