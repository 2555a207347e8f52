"""Text views of a sweep before it runs: the table of its cases and the ``roadvib check``
summary. Nothing here runs a case."""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from typing import Any

from roadvib.results import format_table
from roadvib.sweep.spec import (
    Parameter,
    Sweep,
    SweepError,
    format_value,
    from_dict,
    load,
    scenario_problems,
)

__all__ = ["case_table", "check"]


def _headers(params: Iterable[Parameter]) -> list[str]:
    """Each parameter's column: its name, or its key path where names repeat."""
    names = [p.name for p in params]
    return [p.name if names.count(p.name) == 1 else p.path for p in params]


def case_table(study: Sweep) -> str:
    """The resolved cases of a sweep as plain text, without running anything.

    One line per case: its index, the group varied (one-at-a-time designs), the value of
    every parameter (a column per parameter, headed by its name; by its key path where two
    share a name; floats to 6 significant digits) and the case id, which names its record
    ``DIR/cases/<case_id>.json``.

    Parameters
    ----------
    study : Sweep
        A loaded sweep (:func:`roadvib.sweep.load`, :func:`roadvib.sweep.from_dict`).
    """
    oat = study.design["type"] == "one_at_a_time"
    header = ("case", *(["varied"] if oat else []), *_headers(study.parameters), "case id")
    rows: list[tuple[object, ...]] = [header]
    for c in study.cases:
        values = [format_value(c.values[p.path], digits=6) for p in study.parameters]
        rows.append((c.index, *([c.varied or "(baseline)"] if oat else []), *values, c.case_id))
    return format_table(rows)


def _design_line(study: Sweep) -> str:
    d = study.design
    text: str = d["type"]
    if d.get("samples"):
        text += f", {d['samples']} samples by {d['sampling']} (seed {d['seed']})"
    return text


def _base_line(study: Sweep) -> str:
    # an inline [base] resolves its relative paths against the sweep file itself
    inline = study.base_source is None or study.base_source == study.source
    return "inline [base]" if inline else str(study.base_source)


def check(study: Sweep | str | os.PathLike[str] | Mapping[str, Any]) -> str:
    """Validate a sweep and summarise it for ``roadvib check``: the number of cases and the
    resolved parameters (key path, name, group, base value, levels or distribution).

    Every generated case is validated, not only the base scenario or the first case: a
    level or a drawn value can make some cases invalid and not others (a speed range that
    reaches 0, a height that turns a hump into a pit), ``roadvib sweep`` rejects a file with
    any invalid case before running anything, and validating a case runs none of its
    physics. A file that passes ``check`` is a file that ``roadvib sweep`` will start.

    Parameters
    ----------
    study : Sweep, path or mapping
        A sweep file's path, its parsed TOML, or a loaded :class:`~roadvib.sweep.Sweep`
        (whose base and cases are validated again).

    Returns
    -------
    str
        Plain text, several lines, without a trailing newline.

    Raises
    ------
    SweepError
        Listing every problem with its key path: the sweep file's (``parameters[0].path:
        ...``), the base scenario's (``base: ground.halfspace.density: ...``), or a case's
        (``case 2 (vehicles[0].speed = -1.0): vehicles[0].speed: ...``).
    """
    if isinstance(study, str | os.PathLike):
        study = load(study)
    elif isinstance(study, Mapping):
        study = from_dict(study)
    elif isinstance(study, Sweep):
        problems = scenario_problems(study)
        if problems:
            raise SweepError(problems, str(study.source or ""))
    else:
        raise TypeError(f"check() takes a Sweep, a path or a mapping, got {type(study).__name__}")
    distinct = len({c.case_id for c in study.cases})
    lines = [
        f"sweep: {study.title}" + (f" ({study.source})" if study.source else ""),
        f"base scenario: {_base_line(study)}",
        f"design: {_design_line(study)}",
        f"cases: {len(study.cases)}"
        + (f" ({distinct} distinct scenarios)" if distinct != len(study.cases) else ""),
        f"parameters: {len(study.parameters)}",
        "",
    ]
    rows: list[tuple[object, ...]] = [
        ("key path", "name", "group", "base value", "levels or distribution")
    ]
    for p in study.parameters:
        group = "" if p.group == p.path else p.group
        base = format_value(study.base_values.get(p.path))
        rows.append((p.path, p.name, group, base, p.describe()))
    return "\n".join(lines) + format_table(rows)
