"""A small declarative schema for scenario files: types, units, defaults, key paths.

Validation walks the data once, collects every problem with its key path
(``ground.layers[1].density: must be > 0 kg/m3, got -1800``), suggests the nearest known key
for an unknown one, and returns the data with every default filled in. It holds no physics:
physical limits beyond simple signs are left to the library constructors, whose errors the
scenario layer attaches to the same key paths.
"""

from __future__ import annotations

import difflib
import math
import os
import unicodedata
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "MAX_FILE_BYTES",
    "MAX_INTEGER",
    "MAX_NAME_LENGTH",
    "MAX_PATH_LENGTH",
    "REQUIRED",
    "ArrayOf",
    "Field",
    "Section",
    "Variant",
    "read_text_file",
    "validate",
]


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


#: Marker for a field without default.
REQUIRED: Any = _Required()


#: Longest name or label [characters]: a report repeats it in every table.
MAX_NAME_LENGTH = 200
#: Longest path [characters] (Linux's PATH_MAX).
MAX_PATH_LENGTH = 4096
#: Largest integer a count or a seed may take (numpy's int64).
MAX_INTEGER = 2**63 - 1


def _control_characters(text: str) -> list[str]:
    """The control characters (newline, tab, NUL, ...) in ``text``, as escapes."""
    return sorted({repr(c)[1:-1] for c in text if unicodedata.category(c) == "Cc"})


@dataclass(frozen=True)
class Field:
    """One scalar (or list of scalars) entry.

    Parameters
    ----------
    kind : {'float', 'int', 'str', 'bool', 'floats', 'strs', 'float_or_floats'}
        Expected TOML type; ints are accepted where floats are expected.
    unit : str
        Unit shown in messages and in the template ('' for none).
    default : object
        Value filled in when the key is absent; :data:`REQUIRED` for none.
    minimum, maximum : float, optional
        Bounds; ``exclusive_minimum`` makes the lower bound strict.
    choices : tuple, optional
        Allowed values (strings).
    allow_empty : bool
        A list kind may be empty (``[]``).
    max_length : int
        Longest string accepted [characters] (names are shown in every table and report;
        a path may be longer: :data:`MAX_PATH_LENGTH`).
    help : str
        One-line description used in the commented template.
    """

    kind: str
    unit: str = ""
    default: Any = REQUIRED
    minimum: float | None = None
    maximum: float | None = None
    exclusive_minimum: bool = False
    choices: tuple[Any, ...] | None = None
    allow_empty: bool = False
    max_length: int = MAX_NAME_LENGTH
    help: str = ""

    def check(self, value: Any, path: str, errors: list[str]) -> Any:
        unit = f" {self.unit}" if self.unit else ""
        raw = value
        if self.kind in ("floats", "strs", "float_or_floats"):
            if self.kind == "float_or_floats" and not isinstance(value, list):
                return Field("float", **self._bounds()).check(value, path, errors)
            if not isinstance(value, list) or not (value or self.allow_empty):
                kind = "a list" if self.allow_empty else "a non-empty list"
                errors.append(f"{path}: must be {kind}, got {_short(value)}")
                return None
            item = Field("str" if self.kind == "strs" else "float", **self._bounds())
            out = [item.check(v, f"{path}[{i}]", errors) for i, v in enumerate(value)]
            return out
        if self.kind == "float":
            if isinstance(value, bool) or not isinstance(value, int | float):
                errors.append(f"{path}: must be a number{unit}, got {_short(value)}")
                return None
            try:
                value = float(value)
            except OverflowError:
                errors.append(f"{path}: must be a finite number{unit}, got {_short(value, 20)}")
                return None
            if not math.isfinite(value):
                errors.append(f"{path}: must be finite{unit}, got {_short(value)}")
                return None
        elif self.kind == "int":
            if isinstance(value, bool) or not isinstance(value, int):
                errors.append(f"{path}: must be an integer, got {_short(value)}")
                return None
            if abs(value) > MAX_INTEGER:
                errors.append(f"{path}: must be at most {MAX_INTEGER} in size, got {_short(value)}")
                return None
        elif self.kind == "str":
            if not isinstance(value, str):
                errors.append(f"{path}: must be a string, got {_short(value)}")
                return None
            if len(value) > self.max_length:
                errors.append(
                    f"{path}: must be at most {self.max_length} characters, got {len(value)}"
                )
                return None
            bad = _control_characters(value)
            if bad:
                errors.append(
                    f"{path}: must not contain control characters ({', '.join(bad)}), "
                    f"got {_short(value)}"
                )
                return None
        elif self.kind == "bool":
            if not isinstance(value, bool):
                errors.append(f"{path}: must be true or false, got {_short(value)}")
                return None
        if self.choices is not None and value not in self.choices:
            hint = suggest(str(value), [str(c) for c in self.choices])
            allowed = ", ".join(map(repr, self.choices))
            errors.append(f"{path}: must be one of {allowed}, got {_short(value)}{hint}")
            return None
        if self.minimum is not None:
            bad = value <= self.minimum if self.exclusive_minimum else value < self.minimum
            if bad:
                op = ">" if self.exclusive_minimum else ">="
                errors.append(f"{path}: must be {op} {self.minimum:g}{unit}, got {_short(raw)}")
                return None
        if self.maximum is not None and value > self.maximum:
            errors.append(f"{path}: must be <= {self.maximum:g}{unit}, got {_short(raw)}")
            return None
        return value

    def _bounds(self) -> dict[str, Any]:
        return {
            "max_length": self.max_length,
            "unit": self.unit,
            "minimum": self.minimum,
            "maximum": self.maximum,
            "exclusive_minimum": self.exclusive_minimum,
            "choices": self.choices,
        }


@dataclass(frozen=True)
class Section:
    """A TOML table with known keys."""

    fields: Mapping[str, Any]
    required: bool = False
    help: str = ""
    #: an absent table stays absent (its defaults are not filled in): what it describes
    #: exists only where the user writes it (a receiver's building)
    absent_is_none: bool = False


@dataclass(frozen=True)
class ArrayOf:
    """A TOML array of tables, each validated by ``item`` (a Section or Variant)."""

    item: Any
    min_items: int = 0
    default: Any = field(default_factory=list)
    help: str = ""


@dataclass(frozen=True)
class Variant:
    """A table whose keys depend on a discriminating key (``type`` or ``preset``)."""

    key: str
    variants: Mapping[str, Section]
    default: str | None = None
    help: str = ""


def suggest(name: str, known: Iterable[Any]) -> str:
    """``" (did you mean 'x'?)"`` for the entry of ``known`` closest to ``name``, or ''.

    The comparison ignores case first (``"UK"`` suggests ``"uk"``), then looks for the
    closest spelling (difflib, ratio >= 0.6), in either case.
    """
    known = list(known)
    by_case = {str(k).lower(): k for k in known}
    close = [by_case[name.lower()]] if name.lower() in by_case else []
    if not close:
        lowered = difflib.get_close_matches(name.lower(), list(by_case), n=1, cutoff=0.6)
        close = [by_case[lowered[0]]] if lowered else []
    return f" (did you mean {close[0]!r}?)" if close else ""


def validate(
    data: Mapping[str, Any], spec: Section, path: str = ""
) -> tuple[dict[str, Any], list[str]]:
    """Validate ``data`` against ``spec``; return (data with defaults, list of errors)."""
    errors: list[str] = []
    resolved = _validate_section(data, spec, path, errors)
    return resolved, errors


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _validate_value(value: Any, spec: Any, path: str, errors: list[str]) -> Any:
    if isinstance(spec, Field):
        return spec.check(value, path, errors)
    if isinstance(spec, Section):
        if not isinstance(value, Mapping):
            errors.append(f"{path}: must be a table, got {_short(value)}")
            return None
        return _validate_section(value, spec, path, errors)
    if isinstance(spec, Variant):
        if not isinstance(value, Mapping):
            errors.append(f"{path}: must be a table, got {_short(value)}")
            return None
        kind = value.get(spec.key, spec.default)
        if kind is None:
            errors.append(f"{_join(path, spec.key)}: missing; one of {sorted(spec.variants)}")
            return None
        if not isinstance(kind, str):
            errors.append(
                f"{_join(path, spec.key)}: must be a string, one of "
                f"{', '.join(sorted(spec.variants))}; got {kind!r}"
            )
            return None
        if kind not in spec.variants:
            hint = suggest(str(kind), spec.variants)
            errors.append(
                f"{_join(path, spec.key)}: unknown {spec.key} {kind!r}{hint}; "
                f"known: {', '.join(sorted(spec.variants))}"
            )
            return None
        body = {k: v for k, v in value.items() if k != spec.key}
        out = _validate_section(body, spec.variants[kind], path, errors)
        return {spec.key: kind, **out}
    if isinstance(spec, ArrayOf):
        if not isinstance(value, list):
            errors.append(f"{path}: must be an array of tables ([[{path}]]), got {_short(value)}")
            return None
        if len(value) < spec.min_items:
            errors.append(f"{path}: needs at least {spec.min_items} entr(y/ies), got {len(value)}")
        return [_validate_value(v, spec.item, f"{path}[{i}]", errors) for i, v in enumerate(value)]
    raise TypeError(f"bad schema node at {path}: {spec!r}")  # pragma: no cover


def _validate_section(
    data: Mapping[str, Any], spec: Section, path: str, errors: list[str]
) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key in data:
        if key not in spec.fields:
            errors.append(f"{_join(path, key)}: unknown key{suggest(key, spec.fields)}")
    for key, sub in spec.fields.items():
        sub_path = _join(path, key)
        if key in data:
            out[key] = _validate_value(data[key], sub, sub_path, errors)
            continue
        default = _default_of(sub)
        if default is REQUIRED:
            errors.append(f"{sub_path}: missing (required)")
        elif default is not None:
            out[key] = default() if callable(default) else default
    return out


def _default_of(spec: Any) -> Any:
    if isinstance(spec, Field):
        return spec.default
    if isinstance(spec, Section):
        if spec.required:
            return REQUIRED
        if spec.absent_is_none:
            return None
        # an absent optional table is validated as empty, so its own defaults appear
        return lambda: _validate_section({}, spec, "", [])
    if isinstance(spec, ArrayOf):
        return REQUIRED if spec.min_items > 0 else (lambda: list(spec.default))
    if isinstance(spec, Variant):
        if spec.default is None:
            return REQUIRED
        return lambda: _validate_value({}, spec, "", [])
    return REQUIRED  # pragma: no cover


def _short(value: Any, limit: int = 60) -> str:
    """``repr(value)`` cut to ``limit`` characters (a message quotes what it refuses, not a
    20 000-character name or a 400-digit number)."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10**limit:
        return f"an integer of {len(str(abs(value)))} digits"
    text = repr(value)
    return text if len(text) <= limit else f"{text[: limit - 5]}... ({len(text)} characters)"


#: The largest scenario, sweep or design file read [B] (a scenario is a few kB).
MAX_FILE_BYTES = 16 * 2**20


def read_text_file(
    path: str | os.PathLike[str], what: str = "file", limit: int = MAX_FILE_BYTES
) -> str:
    """The UTF-8 text of the regular file ``path`` (a scenario, sweep or design file).

    Raises
    ------
    ValueError
        Naming the file (and the line of a byte that is not UTF-8 text): not a regular
        file, larger than ``limit`` bytes, unreadable, binary or in another encoding.
    """
    import os
    import stat

    try:
        st = os.stat(path)
        if not stat.S_ISREG(st.st_mode):
            raise ValueError(f"cannot read {what} {path}: not a regular file")
        if st.st_size > limit:
            raise ValueError(
                f"cannot read {what} {path}: {st.st_size} bytes, more than {limit} "
                "(is it a TOML file?)"
            )
        with open(path, "rb") as fh:
            raw = fh.read(limit + 1)
    except OSError as exc:
        raise ValueError(f"cannot read {what} {path}: {exc.strerror}") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        raise ValueError(
            f"cannot read {what} {path}: line {line} is not UTF-8 text (byte "
            f"0x{raw[exc.start]:02x}); save the file as UTF-8"
        ) from None
    if "\x00" in text:
        line = text.count("\n", 0, text.index("\x00")) + 1
        raise ValueError(f"cannot read {what} {path}: line {line} holds binary data")
    return text
