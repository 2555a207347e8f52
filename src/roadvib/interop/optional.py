"""The optional libraries of the exports, imported only when an export is called.

pandas, xarray and ObsPy are extras of roadvib (``pip install 'roadvib[pandas]'``,
``[xarray]``, ``[obspy]``, or ``[io]`` for the three); matplotlib is a dependency.
"""

from __future__ import annotations

import importlib
import types

__all__ = ["EXTRAS", "require"]

#: The extra of ``pyproject.toml`` that installs each optional library.
EXTRAS = {"pandas": "pandas", "xarray": "xarray", "obspy": "obspy"}


def require(module: str, purpose: str) -> types.ModuleType:
    """The module ``module`` (``"pandas"``, ``"xarray"``, ``"obspy"``), imported now.

    Parameters
    ----------
    module : str
        The library's import name.
    purpose : str
        What needs it, for the message (``"GroundMotion.to_xarray()"``).

    Raises
    ------
    ImportError
        When it is not installed, naming the extra that installs it.
    """
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        extra = EXTRAS.get(module, module)
        raise ImportError(
            f"{purpose} needs {module}, which is not installed: pip install 'roadvib[{extra}]' "
            f"(or 'roadvib[io]' for pandas, xarray and ObsPy)"
        ) from exc
