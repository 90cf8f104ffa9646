"""Optional dependencies: figures need matplotlib (``[plot]``), cluster builds dask (``[dask]``).

`require` imports one or says which extra installs it; the command line turns
`MissingExtraError` into a one-line message.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from tablegen.errors import TablegenError

__all__ = ["MissingExtraError", "require"]


class MissingExtraError(TablegenError, ModuleNotFoundError):
    """An optional dependency that is not installed; the message names the extra."""


def require(module: str, extra: str, purpose: str) -> ModuleType:
    """``import module``, or a `MissingExtraError` that names the extra to install."""
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        raise MissingExtraError(
            f"{purpose} needs {module.split('.')[0]}, which is not installed: "
            f"pip install 'wheelrail-tables[{extra}]'") from exc
