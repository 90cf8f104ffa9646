"""The numba kernels of the runtime, by their user-facing import path.

``from lookup.kernels import forces_point, geometry_point, ...`` as in README.md and examples/:
the per-point njit API (`lookup.points`), the batch kernels (`lookup.pipelines`), the load
sharing (`lookup.physics.share_load`) and the output columns (`lookup.layout`). They take the
packed table ``Table.kernel_args()`` (layout: `lookup.layout`; interpolation rules:
`lookup.interp`).
"""

from lookup.layout import (
    FORCE_FIELDS,
    NFIELD,
    NFORCE,
    NRESULTANT,
    RESULTANT_FIELDS,
    shear_modulus,
    slot_count,
)
from lookup.physics import share_load
from lookup.pipelines import creep_kernel, forces_kernel, geometry_kernel
from lookup.points import (
    creep_point,
    forces_point,
    geometry_point,
    kalker_coefficients,
    kalker_kernel,
)

__all__ = ["FORCE_FIELDS", "NFIELD", "NFORCE", "NRESULTANT", "RESULTANT_FIELDS", "creep_kernel",
           "creep_point", "forces_kernel", "forces_point", "geometry_kernel", "geometry_point",
           "kalker_coefficients", "kalker_kernel", "shear_modulus", "share_load", "slot_count"]
