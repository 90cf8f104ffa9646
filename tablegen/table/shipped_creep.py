"""Precomputed exact-theory creep tables shipped with the package (``tablegen/data/``).

An exact creep table of the default exact grid takes most of an hour on 2 cores, longer than a
first ``make demo`` should wait; it depends only on its creep grid, Poisson's ratio and the exact
solver's grid (not on profiles or Young's modulus). A build whose exact creep table is one of
`SHIPPED` (same grid, nu, solver grid) seeds its creep tasks from the shipped file instead of
computing them. Each file is verified before use by the sha256 of its values, fixed here, so a
damaged or replaced file is refused, never served; `tests/test_shipped_creep.py` also recomputes
nodes of it with the current solver, so a changed solver cannot leave a stale file behind.

A shipped file is written by the project's own command from a finished exact build::

    tablegen build S1002 UIC60 --creep-model exact --creep-grid 31x21x11x21 --out T.zarr
    python -m tablegen.table.shipped_creep T.zarr tablegen/data/exact_creep_nu0.28.npz

which prints the sha256 to enter in `SHIPPED`.
"""

from __future__ import annotations

import json
import sys
from dataclasses import asdict
from pathlib import Path

import numpy as np

from lookup.format import array_sha256
from tablegen.errors import TablegenError
from tablegen.table.grid import EXACT_CREEP, CreepGrid

DATA = Path(__file__).resolve().parents[1] / "data"

SHIPPED_GRID = EXACT_CREEP
"""The creep grid of the shipped exact table (31 ln(a/b) x 21 s x 11 t x 21 sigma nodes over
the default ranges): the default creep grid of exact builds."""

SHIPPED: dict[str, str] = {
    "exact_creep_nu0.28.npz":
        "db010acba2133da52f08392030cf0746c81657a38973f59b0587f2a7da6e7f88",
}
"""Shipped file name -> sha256 of its float64 values (`lookup.format.array_sha256`)."""


class ShippedCreepError(TablegenError, ValueError):
    """A shipped creep table that fails its checksum, or a table `write_shipped` cannot use."""


def shipped_key(grid: CreepGrid, nu: float, nx: int, ny: int) -> str:
    """The identity of an exact creep table: creep grid, Poisson's ratio, solver grid."""
    return json.dumps({"model": "exact", "grid": asdict(grid), "nu": nu, "nx": nx, "ny": ny},
                      sort_keys=True)


def _stored_key(text: str) -> str:
    """A shipped file's key in today's form: files written before the spin exponent existed
    (`CreepGrid.spin_exponent`) hold sqrt(a/b) weights, spin_exponent 0.5; before the creep
    map's magnitude exponent, s power and split, the magnitude weighted as the spin share
    (magnitude_exponent = spin_exponent), s = M/(M + c) (s_power 1) and no split (nor warp)."""
    key = json.loads(text)
    grid = key["grid"]
    grid.setdefault("spin_exponent", 0.5)
    grid.setdefault("magnitude_exponent", grid["spin_exponent"])
    grid.setdefault("s_power", 1.0)
    grid.setdefault("s_split", 0.0)
    grid.setdefault("s_warp", 0.0)
    return json.dumps(key, sort_keys=True)


def shipped_creep(grid: CreepGrid, nu: float, nx: int, ny: int) -> np.ndarray | None:
    """The shipped exact creep table of this grid, nu and solver grid, (n_ab, n_s, n_t,
    n_sigma, 3) float64 normalised (Fx, Fy)/(mu N), Mz/(mu N sqrt(ab)), or None if none is
    shipped. A shipped file whose values do not match their sha256 raises
    `ShippedCreepError` (a one-line error of the CLI, never a served table)."""
    key = shipped_key(grid, nu, nx, ny)
    for name, digest in SHIPPED.items():
        path = DATA / name
        if not path.exists():
            continue
        with np.load(path, allow_pickle=False) as z:
            if _stored_key(str(z["key"])) != key:
                continue
            F = np.ascontiguousarray(z["F"], dtype=np.float64)
        if array_sha256(F) != digest:
            raise ShippedCreepError(f"shipped creep table {path}: its values do not match the "
                                    "sha256 of tablegen.table.shipped_creep.SHIPPED (damaged or "
                                    "replaced file)")
        return F
    return None


def write_shipped(table: Path, out: Path) -> str:
    """Write the exact creep table of the finished zarr table ``table`` to ``out`` (npz: F and
    its `shipped_key`) and return the sha256 of its values."""
    import zarr

    root = zarr.open_group(str(table), mode="r")
    attrs = root.attrs.asdict()
    if not attrs.get("complete"):
        raise ShippedCreepError(f"{table}: not a complete table")
    if attrs.get("creep_model") != "exact":
        raise ShippedCreepError(f"{table}: not an exact-theory table (creep_model "
                         f"{attrs.get('creep_model')!r})")
    grid = CreepGrid(**json.loads(_stored_key(json.dumps({"grid": attrs["grids"]["creep"]})))[
        "grid"])  # a table's grid in today's form (the fields it predates at their old values)
    key = shipped_key(grid, attrs["material"]["nu"], attrs["exact"]["nx"], attrs["exact"]["ny"])
    F = np.ascontiguousarray(root["creep/F"][...], dtype=np.float64)
    np.savez_compressed(out, F=F, key=np.array(key))
    return array_sha256(F)


if __name__ == "__main__":
    print(write_shipped(Path(sys.argv[1]), Path(sys.argv[2])))
