"""Unit factors of the command line and the profile files: a value in mm times `MM` is in m.

Everything inside tablegen is SI (m, rad, N, Pa); mm and mrad exist only at the edges.
"""

MM = 1e-3
"""1 mm in m."""

MRAD = 1e-3
"""1 mrad in rad."""

GPA = 1e9
"""1 GPa in Pa."""
