"""Root attributes of an HDF5 table as native HDF5 (docs/FORMAT.md §HDF5): no JSON text.

A C or Fortran code reads them with the HDF5 library alone:

- a scalar attribute of the root group per text or number: text as a fixed-length UTF-8
  string (`H5T_STRING`, NUL-padded), an integer as int64, a real number as float64, true/false
  as int8 1/0 (netCDF's byte; the one use of int8), a list as a 1-D attribute of one of these
  types (an empty list: an int64 attribute of null dataspace);
- a mapping (``placement``, ``material``, ``grids``, ``fastsim``, an exact table's ``exact``)
  as a group of the root of the same name holding its entries: ``/material`` has the
  attributes ``E``, ``nu``, ``G``; a mapping inside it is a subgroup (``/grids/pose/ty`` has
  ``start``, ``stop``, ``step``);
- the two maps keyed by array path mirror the arrays: the manifest entry of ``pose/gap`` is the
  group ``/manifest/pose/gap`` (attributes ``shape``, ``dtype``, ``sha256``), its unit the
  attribute ``gap`` of ``/units/pose``.

A root group that holds no dataset is metadata; one that holds a dataset is data (``pose``...).
`read_attrs` gives back exactly the JSON values `write_attrs` was given (the canonical form
`lookup.format.attributes_sha256` hashes, the same for a zarr table), or TableError.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

#: Root attributes that map array paths ("pose/gap") to a record (manifest) or a value (units).
PATH_KEYED = {"manifest": True, "units": False}
#: Deepest nesting of metadata groups read (the manifest's: /manifest/group/array) and most
#: attributes and groups read: a crafted file cannot make the open walk without end.
MAX_DEPTH = 6
MAX_ENTRIES = 100_000


def _name(key: Any) -> str:
    if not isinstance(key, str) or key in ("", ".", "..") or "/" in key or "\0" in key:
        raise ValueError(f"{key!r} cannot name an HDF5 attribute or group of a table")
    return key


def _text(value: str) -> np.ndarray:
    if "\0" in value:
        raise ValueError(f"text {value[:40]!r} holds a NUL character")
    data = value.encode()
    import h5py

    return np.array(data, dtype=h5py.string_dtype("utf-8", max(1, len(data))))


def native(value: Any):
    """The HDF5 attribute value of one JSON scalar or list (module docstring)."""
    import h5py

    if isinstance(value, bool):
        return np.int8(value)
    if isinstance(value, int):
        return np.int64(value)
    if isinstance(value, float):
        return np.float64(value)
    if isinstance(value, str):
        return _text(value)
    if isinstance(value, list):
        if not value:
            return h5py.Empty("<i8")
        kinds = {bool if isinstance(v, bool) else type(v) for v in value}
        if kinds == {str}:
            data = [v.encode() for v in value]
            if any(b"\0" in d for d in data):
                raise ValueError("a list of text holding a NUL character")
            return np.array(data, dtype=h5py.string_dtype("utf-8", max(1, *map(len, data))))
        if len(kinds) == 1 and kinds <= {bool, int, float}:
            return np.array(value, dtype={bool: np.int8, int: np.int64, float: np.float64}[
                kinds.pop()])
    raise TypeError(f"{value!r}: not a table attribute value (text, number, true/false, a list "
                    "of one of these, or a mapping)")


def _write_group(group, mapping: Mapping[str, Any]) -> None:
    for key, value in mapping.items():
        if isinstance(value, Mapping):
            _write_group(group.create_group(_name(key)), value)
        else:
            group.attrs[_name(key)] = native(value)


def _write_paths(group, mapping: Mapping[str, Any], records: bool) -> None:
    for path, value in mapping.items():
        if not isinstance(path, str):
            raise ValueError(f"{path!r} is not an array path")
        parts = [_name(p) for p in path.split("/")]
        if records:
            if not isinstance(value, Mapping):
                raise TypeError(f"{path!r}: {value!r} is not a table attribute value of the "
                                "manifest (a mapping)")
            _write_group(group.require_group("/".join(parts)), value)
        else:
            where = group.require_group("/".join(parts[:-1])) if parts[:-1] else group
            where.attrs[_name(parts[-1])] = native(value)


def _member(group, key: str):
    """The group or dataset ``key`` of ``group`` if it is a hard link, else None (a soft or
    external link is never followed)."""
    import h5py

    return group[key] if isinstance(group.get(key, getlink=True), h5py.HardLink) else None


def _holds_data(group) -> bool:
    """True for a data group (one holding a dataset: ``pose``...), False for metadata."""
    import h5py

    return any(group.get(k, getclass=True) is h5py.Dataset for k in group)


def write_attrs(file, attrs: Mapping[str, Any]) -> None:
    """Store (or replace) the root attributes ``attrs`` (JSON values) in the open h5py file."""
    for key, value in attrs.items():
        _name(key)
        if key in file.attrs:
            del file.attrs[key]
        if key in file:
            if _holds_data(file[key]):
                raise ValueError(f"root attribute {key!r} would replace the data group {key!r}")
            del file[key]
        if isinstance(value, Mapping):
            if key in PATH_KEYED:
                _write_paths(file.create_group(key), value, PATH_KEYED[key])
            else:
                _write_group(file.create_group(key), value)
        else:
            file.attrs[key] = native(value)


class _Budget:
    """Counts what a read walks: entries, bytes of attributes (TableError past the limits)."""

    def __init__(self, where: str, max_bytes: int):
        self.where, self.max_bytes, self.entries, self.bytes = where, max_bytes, 0, 0

    def take(self, nbytes: int = 0) -> None:
        from lookup.format import TableError

        self.entries += 1
        self.bytes += nbytes
        if self.entries > MAX_ENTRIES or self.bytes > self.max_bytes:
            raise TableError(f"{self.where}: root metadata of more than {MAX_ENTRIES} entries "
                             f"or {self.max_bytes} bytes: not a table's")


def _size(attrs, key: str) -> int:
    """Bytes an attribute takes in the file (0 for an empty one, whose size HDF5 won't give)."""
    try:
        return attrs.get_id(key).get_storage_size()
    except RuntimeError:
        return 0


def json_value(raw: Any, where: str) -> Any:
    """The JSON value of one stored attribute (the inverse of `native`)."""
    import h5py

    from lookup.format import TableError

    if isinstance(raw, h5py.Empty):
        return []
    a = np.asarray(raw)
    kind = a.dtype.kind
    if a.ndim > 1 or kind not in "SUOiuf":
        raise TableError(f"{where}: an HDF5 attribute of type {a.dtype} and shape {a.shape} "
                         "is not a table attribute (text, number, 0/1, a 1-D list of these)")
    if kind in "SUO":
        try:
            items = [v.decode() if isinstance(v, bytes) else v for v in a.ravel().tolist()]
        except UnicodeDecodeError as exc:
            raise TableError(f"{where}: text that is not UTF-8: {exc}") from None
        if not all(isinstance(v, str) for v in items):
            raise TableError(f"{where}: an object attribute that is not text")
    elif kind == "i" and a.dtype.itemsize == 1:
        items = [bool(v) for v in a.ravel().tolist()]
    else:
        items = a.ravel().tolist()
    return items[0] if a.ndim == 0 else items


def _read_group(group, where: str, budget: _Budget, depth: int) -> dict[str, Any]:
    import h5py

    from lookup.format import TableError

    if depth > MAX_DEPTH:
        raise TableError(f"{where}: metadata groups nested deeper than {MAX_DEPTH}")
    out: dict[str, Any] = {}
    for key in group.attrs:
        budget.take(_size(group.attrs, key))
        out[key] = json_value(group.attrs[key], f"{where}: attribute {group.name}:{key}")
    for key in group:
        budget.take()
        obj = _member(group, key)
        if not isinstance(obj, h5py.Group) or key in out:
            raise TableError(f"{where}: {obj.name if obj is not None else key!r} in the "
                             "metadata is not a group of attributes")
        out[key] = _read_group(obj, where, budget, depth + 1)
    return out


def _flatten(tree: dict[str, Any], records: bool) -> dict[str, Any]:
    """{'pose': {'gap': x}} -> {'pose/gap': x}; with ``records`` a mapping of no mapping is x."""
    out: dict[str, Any] = {}
    for key, value in tree.items():
        leaf = not isinstance(value, dict) or (
            records and not any(isinstance(v, dict) for v in value.values()))
        if leaf:
            out[key] = value
        else:
            out.update({f"{key}/{p}": v for p, v in _flatten(value, records).items()})
    return out


def read_attrs(file, where: str, max_bytes: int) -> dict[str, Any]:
    """The root attributes of the open h5py ``file`` as JSON values (`write_attrs` inverted).

    ``where`` names the table in messages; more than ``max_bytes`` of attributes (or
    `MAX_ENTRIES` entries, or groups nested deeper than `MAX_DEPTH`) is refused.
    """
    import h5py

    from lookup.format import TableError

    budget = _Budget(where, max_bytes)
    out: dict[str, Any] = {}
    for key in file.attrs:
        budget.take(_size(file.attrs, key))
        out[key] = json_value(file.attrs[key], f"{where}: root attribute {key!r}")
    for key in file:
        obj = _member(file, key)
        if not isinstance(obj, h5py.Group) or _holds_data(obj):
            continue  # data: pose/, creep/, ...
        if key in out:
            raise TableError(f"{where}: {key!r} is both a root attribute and a group")
        tree = _read_group(obj, where, budget, 1)
        out[key] = _flatten(tree, PATH_KEYED[key]) if key in PATH_KEYED else tree
    return out
