"""One result object in one file: numpy's ``.npz`` archive with a JSON header.

Every array of the object is an entry of the archive, written as it is (dtype, shape and
bytes: a load gives the same bits), and everything else -- numbers, strings, the metadata and
processing dicts, nested roadvib objects such as the deterministic ``GroundMotion`` of a
``PassageStatistics`` or the ``Profile`` in a pass's metadata -- is a JSON tree in the entry
``header`` that names the arrays it holds. Python floats go through JSON by their shortest
repr, which reads back to the same float; NaN and infinities are kept.

Why this format and not netCDF: it needs numpy alone (netCDF needs xarray, h5netcdf and h5py),
it is the format of roadvib's other saved tables (``Site.save``, the map table) and of a run's
``data.npz``, it holds nested metadata exactly (netCDF attributes hold flat strings and
numbers), and it is read without pickle (``allow_pickle=False``), so a file cannot run code.
A user who wants netCDF writes ``obj.to_xarray().to_netcdf(path)``.

Nested objects are roadvib's own dataclasses only: a file names each by its module and class
(``roadvib.profiles:Profile``) and :func:`load_object` rebuilds it through its constructor
(its checks included); a class outside roadvib is refused, when saving and when loading.
"""

from __future__ import annotations

import dataclasses
import importlib
import json
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import numpy.typing as npt

from roadvib import atomic

__all__ = ["FORMAT", "load_object", "save_object"]

#: The ``format`` of the header of a saved object.
FORMAT = "roadvib-object/1"
#: The type of the object :func:`load_object` reads.
_T = TypeVar("_T")

_MARKS = ("__array__", "__scalar__", "__tuple__", "__dict__", "__dataclass__", "__path__")


def _type_name(cls: type) -> str:
    return f"{cls.__module__}:{cls.__qualname__}"


def _encode(value: object, arrays: dict[str, npt.NDArray[Any]], where: str) -> Any:
    """The JSON tree of ``value``; its arrays go into ``arrays`` (named ``a0``, ``a1``...)."""
    if isinstance(value, np.ndarray | np.generic):
        array = np.asarray(value)
        if array.dtype.hasobject:
            raise TypeError(f"{where}: an array of Python objects cannot be saved (no pickle)")
        key = f"a{len(arrays)}"
        arrays[key] = array
        return {"__array__" if isinstance(value, np.ndarray) else "__scalar__": key}
    if value is None or isinstance(value, bool | int | float | str):
        return value
    if isinstance(value, tuple):
        return {"__tuple__": [_encode(v, arrays, f"{where}[{i}]") for i, v in enumerate(value)]}
    if isinstance(value, list):
        return [_encode(v, arrays, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, dict):
        plain = all(isinstance(k, str) and k not in _MARKS for k in value)
        if plain:
            return {k: _encode(v, arrays, f"{where}[{k!r}]") for k, v in value.items()}
        items = [
            [_encode(k, arrays, where), _encode(v, arrays, f"{where}[{k!r}]")]
            for k, v in value.items()
        ]
        return {"__dict__": items}
    if isinstance(value, Path):
        return {"__path__": str(value)}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        cls = type(value)
        if not cls.__module__.startswith("roadvib."):
            raise TypeError(
                f"{where}: a {_type_name(cls)} is not a roadvib type and cannot be saved"
            )
        fields = {
            f.name: _encode(getattr(value, f.name), arrays, f"{where}.{f.name}")
            for f in dataclasses.fields(value)
        }
        return {"__dataclass__": _type_name(cls), "fields": fields}
    raise TypeError(
        f"{where}: a {type(value).__name__} cannot be saved (numbers, strings, arrays, lists, "
        "tuples, dicts and roadvib's own objects can)"
    )


def _roadvib_class(name: str, path: atomic.StrPath) -> type:
    module, _, qualname = name.partition(":")
    if module != "roadvib" and not module.startswith("roadvib."):
        raise ValueError(f"{path} names {name!r}, not a roadvib type: refused")
    cls: Any = importlib.import_module(module)
    for part in qualname.split("."):
        cls = getattr(cls, part)
    if not (isinstance(cls, type) and dataclasses.is_dataclass(cls)):
        raise ValueError(f"{path} names {name!r}, which is not a roadvib result type")
    return cls


def _decode(tree: Any, arrays: dict[str, npt.NDArray[Any]], path: atomic.StrPath) -> Any:
    if isinstance(tree, list):
        return [_decode(v, arrays, path) for v in tree]
    if not isinstance(tree, dict):
        return tree
    if "__array__" in tree:
        return arrays[tree["__array__"]]
    if "__scalar__" in tree:
        return arrays[tree["__scalar__"]][()]
    if "__tuple__" in tree:
        return tuple(_decode(v, arrays, path) for v in tree["__tuple__"])
    if "__dict__" in tree:
        return {_decode(k, arrays, path): _decode(v, arrays, path) for k, v in tree["__dict__"]}
    if "__path__" in tree:
        return Path(tree["__path__"])
    if "__dataclass__" in tree:
        cls = _roadvib_class(tree["__dataclass__"], path)
        values = {k: _decode(v, arrays, path) for k, v in tree["fields"].items()}
        init = {f.name for f in dataclasses.fields(cls) if f.init}
        obj = cls(**{k: v for k, v in values.items() if k in init})
        for k, v in values.items():
            if k not in init:
                object.__setattr__(obj, k, v)
        return obj
    return {k: _decode(v, arrays, path) for k, v in tree.items()}


def npz_path(path: atomic.StrPath) -> Path:
    """``path`` with the ``.npz`` suffix numpy gives it (added when missing)."""
    path = Path(path)
    return path if path.suffix == ".npz" else path.with_name(path.name + ".npz")


def save_object(path: atomic.StrPath, obj: object) -> Path:
    """Write ``obj`` (a roadvib result dataclass) to ``path`` [``.npz``], atomically.

    Returns
    -------
    Path
        The file written: ``path``, with ``.npz`` added when it has another suffix (as
        :func:`numpy.savez` does).

    Raises
    ------
    TypeError
        A value that cannot be saved (an object that is not roadvib's), named by its place
        in the object (``GroundMotion.metadata['site']``).
    """
    from roadvib import __version__

    arrays: dict[str, npt.NDArray[Any]] = {}
    tree = _encode(obj, arrays, type(obj).__name__)
    header = {
        "format": FORMAT,
        "type": _type_name(type(obj)),
        "roadvib_version": __version__,
        "object": tree,
    }
    target = npz_path(path)
    with atomic.replace_file(target) as tmp, open(tmp, "wb") as fh:
        # the arrays are named a0, a1, ..., never savez's keyword allow_pickle: bool
        np.savez(fh, header=np.array(json.dumps(header)), **arrays)  # type: ignore[arg-type]
    return target


def load_object(path: atomic.StrPath, cls: type[_T]) -> _T:
    """The object of type ``cls`` saved in ``path`` by :func:`save_object`.

    Raises
    ------
    ValueError
        The file is not a saved roadvib object, or holds another type (named).
    """
    with np.load(path, allow_pickle=False) as data:
        if "header" not in data.files:
            raise ValueError(f"{path} is not a saved roadvib object (no header)")
        header = json.loads(str(data["header"]))
        if not isinstance(header, dict) or header.get("format") != FORMAT:
            got = header.get("format") if isinstance(header, dict) else None
            raise ValueError(f"{path} is not a saved roadvib object ({FORMAT}), got {got!r}")
        saved = _roadvib_class(header["type"], path)
        if not issubclass(saved, cls):
            raise ValueError(
                f"{path} holds a {saved.__name__}, not a {cls.__name__}: read it with "
                f"{saved.__name__}.load"
            )
        arrays = {k: data[k] for k in data.files if k != "header"}
    obj = _decode(header["object"], arrays, path)
    if not isinstance(obj, cls):  # a header whose object is not of the type it names
        raise ValueError(f"{path} does not hold a {cls.__name__} (a damaged file)")
    return obj
