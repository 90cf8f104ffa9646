"""The theory that fills a normalised creep table: FASTSIM or Kalker's exact theory.

Both take FASTSIM's reduced creepages ``ux, uy, uphi`` (-, :mod:`lookup.similarity`; ``+-inf``:
full sliding) and ``a/b`` and return ``(Fx/(mu N), Fy/(mu N), Mz/(mu N sqrt(ab)))`` of the rail on
the wheel (`tablegen.mechanics.fastsim.fastsim_normalised_batch`,
`tablegen.mechanics.exact.exact_normalised_batch`). FASTSIM's normalised forces depend on the
reduced creepages alone; the exact theory's also on Poisson's ratio ``nu`` (beyond Kalker's
c_ij), so an exact creep table holds for one ``nu``. The build (`tablegen.table.build`) and the
check (`tablegen.check`) both compute through `CreepModel.normalised`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lookup.format import CREEP_MODELS
from tablegen.errors import TablegenError
from tablegen.mechanics.exact import DEFAULT_N, exact, exact_normalised_batch
from tablegen.mechanics.fastsim import (
    GRIDS,
    TABLE_NX,
    TABLE_NY,
    fastsim,
    fastsim_normalised_batch,
)

__all__ = ["CREEP_MODELS", "EXACT_SECONDS_PER_POINT", "CreepModel", "CreepModelError"]

FASTSIM_SECONDS_PER_ELEMENT = 7e-9
"""single-core cost of normalised FASTSIM per element and point (s; 2-core development
machine)"""
EXACT_SECONDS_PER_POINT = 0.036
"""single-core cost of `exact_normalised_batch` per creep-table node at the default solver grid
(40 x 40 extrapolated with 20 x 20), s: the mean of 23, 32, 30, 41 and 54 ms measured on 200
random nodes of the default creep grid each at a/b = 1/30, 0.32, 1, 9.7 and 30 (one thread,
2-core machine shared with other jobs); other grids scale as (nx ny)^2 (Gauss-Seidel sweeps of
O(n_contact^2))"""


class CreepModelError(TablegenError, ValueError):
    """An unknown creep model or invalid settings of one."""


@dataclass(frozen=True)
class CreepModel:
    """A creep model and its settings: ``name`` in `CREEP_MODELS`; FASTSIM's ``scheme``,
    ``bound``, ``nx``, ``ny`` and ``grid`` ("adaptive": `tablegen.mechanics.fastsim.element_grid`
    of each contact's a/b; "fixed": nx x ny, the tables before 2026-12-25); the exact solver's
    grid ``exact_nx x exact_ny`` (extrapolated with the halved grid) and Poisson's ratio ``nu``
    (-, exact only)."""

    name: str = "fastsim"
    scheme: str = "midpoint"
    bound: str = "parabolic"
    nx: int = TABLE_NX
    ny: int = TABLE_NY
    nu: float = 0.28
    exact_nx: int = DEFAULT_N
    exact_ny: int = DEFAULT_N
    grid: str = "adaptive"

    def __post_init__(self) -> None:
        if self.name not in CREEP_MODELS:
            raise CreepModelError(f"creep model {self.name!r}: expected one of "
                                  f"{', '.join(CREEP_MODELS)}")
        if self.grid not in GRIDS:
            raise CreepModelError(f"FASTSIM grid {self.grid!r}: expected one of "
                                  f"{', '.join(GRIDS)}")
        if self.name == "exact" and not all(n >= 4 and n % 2 == 0
                                            for n in (self.exact_nx, self.exact_ny)):
            raise CreepModelError("the exact solver's grid halves for its extrapolation: "
                                  f"exact nx, ny must be even and >= 4, got {self.exact_nx} x "
                                  f"{self.exact_ny}")

    @property
    def exact_settings(self) -> dict[str, int] | None:
        """The exact solver's grid ({"nx", "ny"}; the root attribute ``exact`` of an exact
        table), None for FASTSIM."""
        return {"nx": self.exact_nx, "ny": self.exact_ny} if self.name == "exact" else None

    @classmethod
    def of_attrs(cls, attrs: dict[str, Any]) -> CreepModel:
        """The creep model a table's root attributes (or `BuildConfig.describe`) record; a
        table without ``creep_model`` is a FASTSIM table."""
        fs = attrs["fastsim"]
        ex = attrs.get("exact") or {}
        return cls(name=str(attrs.get("creep_model", "fastsim")), scheme=str(fs["scheme"]),
                   bound=str(fs.get("bound", "parabolic")), nx=int(fs["nx"]), ny=int(fs["ny"]),
                   nu=float(attrs["material"]["nu"]), exact_nx=int(ex.get("nx", DEFAULT_N)),
                   exact_ny=int(ex.get("ny", DEFAULT_N)), grid=str(fs.get("grid", "fixed")))

    def normalised(self, ux: ArrayLike, uy: ArrayLike, uphi: ArrayLike, a_over_b: ArrayLike,
                   threads: int | None = None
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``(Fx/(mu N), Fy/(mu N), Mz/(mu N sqrt(ab)))`` at reduced creepages ``ux, uy,
        uphi`` (-) and ``a_over_b`` (-), arrays broadcast. ``threads``: the exact solver's
        threads (default numba's thread count; FASTSIM runs numba's parallel loop)."""
        if self.name == "exact":
            return exact_normalised_batch(ux, uy, uphi, a_over_b, self.nu, self.exact_nx,
                                          self.exact_ny, threads=threads)
        return fastsim_normalised_batch(ux, uy, uphi, a_over_b, self.nx, self.ny, self.scheme,
                                        self.bound, self.grid)

    def forces(self, a: NDArray[np.float64], b: NDArray[np.float64], xi: NDArray[np.float64],
               eta: NDArray[np.float64], phi: NDArray[np.float64], N: NDArray[np.float64],
               mu: float, G: float, c11: NDArray[np.float64], c22: NDArray[np.float64],
               c23: NDArray[np.float64]
               ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``(Fx, Fy, Mz)`` (N, N, N m) of contacts with semi-axes ``a, b`` (m), creepages
        ``xi, eta`` (-), ``phi`` (1/m), loads ``N`` (N), friction ``mu``, shear modulus ``G``
        (Pa) and Kalker's ``c11, c22, c23`` (FASTSIM's flexibilities; the exact theory takes
        ``nu`` instead), arrays broadcast: `tablegen.mechanics.fastsim.fastsim` or
        `tablegen.mechanics.exact.exact` per contact."""
        if self.name == "exact":
            v = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (a, b, xi, eta, phi, N)))
            F = np.array([exact(*p, mu, G, self.nu, self.exact_nx, self.exact_ny)
                          for p in zip(*(x.ravel() for x in v), strict=True)]).reshape(-1, 3)
            return tuple(F[:, k].reshape(v[0].shape) for k in range(3))
        return fastsim(a, b, xi, eta, phi, N, mu, G, c11, c22, c23, nx=self.nx, ny=self.ny,
                       scheme=self.scheme, bound=self.bound, grid=self.grid)

    def seconds_per_point(self) -> float:
        """Rough single-core cost of one point of `normalised` (s)."""
        if self.name == "exact":
            return EXACT_SECONDS_PER_POINT * (self.exact_nx * self.exact_ny / DEFAULT_N**2) ** 2
        return FASTSIM_SECONDS_PER_ELEMENT * self.nx * self.ny
