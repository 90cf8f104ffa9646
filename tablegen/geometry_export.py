"""The classic 1-D contact-geometry table of a wheelset over its lateral shift, as text.

What dynamics codes load as "contact geometry functions" (Δr, contact angles, roll, rolling
radii, contact positions, curvatures, Hertz semi-axes at a reference load, Kalker's
coefficients), one row per wheelset shift y, both wheels. Written by ``tablegen geometry
--export FILE`` and read back by :func:`read_geometry_table`; the format is documented in
docs/FORMAT.md ("Contact-geometry export"). Units in the file are those engineers read: mm,
mrad, rad, 1/m, kN; `read_geometry_table` returns SI.

Format: ``#`` comment lines (the header: what was computed, with which profiles, placement,
material and load; one line per column with its unit; one line per contact jump), then one line
of column names, then whitespace-separated rows, numbers in ``%.9g``. ``nan`` marks a value that
does not exist (no Hertzian ellipse); ``inf`` a second gap where a wheel has one candidate.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tablegen.contact.placement import Placement
from tablegen.contact.wheelset import WheelsetFunctions
from tablegen.errors import TablegenError
from tablegen.mechanics.direct import Material, contact_properties

__all__ = ["FORMAT", "COLUMNS", "GeometryExportError", "geometry_columns",
           "write_geometry_table", "read_geometry_table"]

FORMAT = "tablegen contact-geometry table, format 1"

#: Per-wheel columns: (name, unit in the file, scale SI -> file, description). The file holds
#: each twice, suffixed ``_L`` (left wheel) and ``_R`` (right wheel).
_SIDE_COLUMNS = (
    ("r", "mm", 1e3, "rolling radius"),
    ("gamma", "rad", 1.0, "contact angle (> 0 on the tread of both wheels)"),
    ("y_wheel", "mm", 1e3, "contact point on the wheel profile (profile frame)"),
    ("y_rail", "mm", 1e3, "contact point on the rail profile (profile frame)"),
    ("y_contact", "mm", 1e3, "contact point, track frame, lateral (y left)"),
    ("z_contact", "mm", 1e3, "contact point, track frame, vertical (z up)"),
    ("x_contact", "mm", 1e3, "contact point ahead of the axle plane"),
    ("A", "1/m", 1.0, "relative curvature, rolling direction"),
    ("B", "1/m", 1.0, "relative curvature, lateral"),
    ("a", "mm", 1e3, "Hertz semi-axis, rolling direction, at the reference load"),
    ("b", "mm", 1e3, "Hertz semi-axis, lateral, at the reference load"),
    ("c11", "-", 1.0, "Kalker's coefficient, longitudinal"),
    ("c22", "-", 1.0, "Kalker's coefficient, lateral"),
    ("c23", "-", 1.0, "Kalker's coefficient, spin-lateral"),
    ("second_gap", "mm", 1e3, "gap of the next-lowest candidate contact (two-point closeness)"),
)
_SIDES = (("L", "left"), ("R", "right"))
#: Every column of the file: (name, unit, scale SI -> file, description), in file order.
COLUMNS = (
    ("y", "mm", 1e3, "wheelset lateral shift (> 0 to the left)"),
    ("delta_r", "mm", 1e3, "rolling radius difference r_L - r_R"),
    ("roll", "mrad", 1e3, "wheelset roll (> 0 lifts the left wheel)"),
    ("z", "mm", 1e3, "wheelset centre height relative to nominal"),
    *((f"{n}_{s}", u, k, f"{d}, {side} wheel") for s, side in _SIDES
      for n, u, k, d in _SIDE_COLUMNS),
)


class GeometryExportError(TablegenError, ValueError):
    """A contact-geometry file that cannot be read (the message names the file and line)."""


def geometry_columns(wf: WheelsetFunctions, material: Material, load: float) -> dict:
    """The columns of the export, SI, keyed by `COLUMNS` names: the wheelset functions plus
    Hertz semi-axes at the wheel load ``load`` (N) and Kalker's c_ij of the ellipse."""
    if not (np.isfinite(load) and load > 0):
        raise GeometryExportError(f"reference load {load!r} N: expected a positive load")
    out = {"y": wf.y, "delta_r": wf.delta_r, "roll": wf.roll, "z": wf.z}
    for s, side in _SIDES:
        A, B = getattr(wf, f"A_{side}"), getattr(wf, f"B_{side}")
        props = contact_properties(A, B, np.ones(A.shape, dtype=bool), material)
        cube = np.cbrt(load)
        extra = {"a": props["a1"] * cube, "b": props["b1"] * cube,
                 **{k: props[k] for k in ("c11", "c22", "c23")}}
        for n, *_ in _SIDE_COLUMNS:
            out[f"{n}_{s}"] = extra[n] if n in extra else getattr(wf, f"{n}_{side}")
    return out


def write_geometry_table(path: str | Path, wf: WheelsetFunctions, wheel: str, rail: str,
                         placement: Placement, material: Material, load: float) -> None:
    """Write the contact-geometry table of ``wf`` (module docstring) to ``path``.

    ``wheel``, ``rail``: profile names for the header; ``placement``, ``material``: those the
    functions were computed with (header); ``load``: reference wheel load (N) of the Hertz
    semi-axes.
    """
    cols = geometry_columns(wf, material, load)
    lines = [
        f"# {FORMAT}",
        f"# wheel {wheel}  rail {rail}",
        f"# placement inclination {placement.inclination:.9g} (tangent)  gauge "
        f"{placement.gauge * 1e3:.9g} mm  flange_back {placement.flange_back * 1e3:.9g} mm  "
        f"r0 {placement.r0 * 1e3:.9g} mm",
        f"# yaw {wf.yaw:.9g} rad",
        f"# material E {material.E:.9g} Pa  nu {material.nu:.9g}",
        f"# load {load * 1e-3:.9g} kN (Hertz semi-axes a, b of each wheel at this normal load)",
        "# frames and signs: docs/CONVENTIONS.md (track frame x forward, y left, z up)",
    ]
    lines += [f"# column {i + 1} {n} [{u}] {d}" for i, (n, u, _, d) in enumerate(COLUMNS)]
    lines += [f"# jump {j.side} y {1e3 * j.y_before:.9g} .. {1e3 * j.y_after:.9g} mm  "
              f"gamma {j.gamma_before:.9g} -> {j.gamma_after:.9g} rad" for j in wf.jumps]
    for side, v in (("left", wf.flange_left), ("right", wf.flange_right)):
        if v is not None:
            lines.append(f"# flange_contact {side} y {1e3 * v:.9g} mm")
    lines.append(" ".join(n for n, *_ in COLUMNS))
    table = np.column_stack([np.asarray(cols[n], dtype=float) * k for n, _, k, _ in COLUMNS])
    lines += [" ".join(f"{v:.9g}" for v in row) for row in table]
    Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")


def read_geometry_table(path: str | Path) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """Read a file of :func:`write_geometry_table`: (columns in SI keyed by `COLUMNS` names,
    header records keyed by their first word: ``wheel``, ``placement``, ``load``, ...)."""
    path = Path(path)
    text = path.read_text(encoding="utf-8").splitlines()
    if not text or text[0] != f"# {FORMAT}":
        raise GeometryExportError(f"{path}: line 1: not a '{FORMAT}' file")
    header: dict[str, str] = {}
    names = [n for n, *_ in COLUMNS]
    rows, start = [], None
    for i, line in enumerate(text[1:], start=2):
        if line.startswith("#"):
            key, _, rest = line[1:].strip().partition(" ")
            header[key] = (header[key] + "\n" + rest) if key in header else rest
        elif start is None:
            if line.split() != names:
                raise GeometryExportError(f"{path}: line {i}: expected the column names "
                                          f"{' '.join(names)}")
            start = i
        elif line.strip():
            try:
                vals = [float(v) for v in line.split()]
            except ValueError:
                raise GeometryExportError(f"{path}: line {i}: not a row of numbers") from None
            if len(vals) != len(names):
                raise GeometryExportError(f"{path}: line {i}: {len(vals)} values, expected "
                                          f"{len(names)}")
            rows.append(vals)
    if start is None:
        raise GeometryExportError(f"{path}: no column-name line")
    data = np.array(rows, dtype=float).reshape(-1, len(names))
    return {n: data[:, j] / k for j, (n, _, k, _) in enumerate(COLUMNS)}, header
