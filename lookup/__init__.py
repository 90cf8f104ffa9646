"""lookup: runtime interpolation of wheel-rail contact tables built by tablegen.

Depends on numpy, numba, zarr and h5py only; never imports tablegen.

    from lookup import open_table, creepages
    table = open_table("tables/S1002_UIC60.zarr")
    res = table.forces(ty, roll, yaw, xi, eta, phi, mu=0.3, N=80e3)

Numba users: `lookup.kernels` (functions taking ``table.kernel_args()``: the per-point API of
`lookup.points`, the batch kernels of `lookup.pipelines`, the contact physics of
`lookup.physics`; the packed layout in `lookup.layout`). Importing the package
imports nothing heavy: the names below load their modules (and numba) on first access, so that
``lookup.format`` alone (reading a table's attributes) stays a numpy-only import.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from lookup.format import FORMAT_VERSION, OutsideTableError, TableError
    from lookup.kinematics import creepages
    from lookup.table import CreepResult, Table, open_table

_WHERE = {
    "FORMAT_VERSION": "lookup.format",
    "OutsideTableError": "lookup.format",
    "TableError": "lookup.format",
    "creepages": "lookup.kinematics",
    "CreepResult": "lookup.table",
    "Table": "lookup.table",
    "open_table": "lookup.table",
}

_SUBMODULES = ("cabi", "format", "inline_math", "interp", "kernels", "kinematics", "layout",
               "numba_cache", "physics", "pipelines", "points", "similarity", "table")

__all__ = ["FORMAT_VERSION", "CreepResult", "OutsideTableError", "Table", "TableError",
           "creepages", "open_table"]


def __getattr__(name: str):
    if name in _WHERE:
        return getattr(importlib.import_module(_WHERE[name]), name)
    if name in _SUBMODULES:  # ``import lookup; lookup.kernels.forces_point`` as before
        return importlib.import_module(f"lookup.{name}")
    raise AttributeError(f"module 'lookup' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_WHERE) | set(_SUBMODULES))
