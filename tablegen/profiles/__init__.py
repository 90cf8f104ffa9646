"""Wheel and rail profiles: the :class:`Profile` curve z(y), the named library, :func:`load`.

``profile`` (the curve, the library, `load`), ``io`` (point files: xyz, SIMPACK; smoothing
spline), ``standard`` (analytic definitions from JSON). Frames in docs/CONVENTIONS.md, SI.
"""

from tablegen.profiles.io import ProfileError, ProfileFileError
from tablegen.profiles.profile import (
    LIBRARY_DIR,
    Profile,
    ProfileRangeError,
    UnknownProfileError,
    available,
    load,
)

__all__ = ["LIBRARY_DIR", "Profile", "ProfileError", "ProfileFileError", "ProfileRangeError",
           "UnknownProfileError", "available", "load"]
