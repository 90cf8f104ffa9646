"""Tables other codes read (issue 21, interoperability): native HDF5 attributes and dimension
scales, zarr consolidated metadata, coordinate labels and flags, the format version, and every
attribute the writer emits documented in docs/FORMAT.md."""

from __future__ import annotations

import json
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from lookup import TableError, open_table
from lookup import format as fmt
from lookup.hdf5_attrs import read_attrs, write_attrs
from tests.test_lookup_table import write_synthetic

FORMAT_MD = (Path(__file__).parent.parent / "docs" / "FORMAT.md").read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def tables(tmp_path_factory) -> dict[str, Path]:
    base = tmp_path_factory.mktemp("interop")
    return {"zarr": write_synthetic(base / "t.zarr"), "hdf5": write_synthetic(base / "t.h5",
                                                                              "hdf5")}


def test_hdf5_root_attributes_are_native_numbers_text_and_groups(tables):
    import h5py

    with h5py.File(tables["hdf5"], "r") as fh:
        a = fh.attrs
        assert a["format_version"] == fmt.FORMAT_VERSION and a["format_version"].dtype == "<i8"
        assert a["complete"] == 1 and a["complete"].dtype == "i1"
        assert a["wheel"] == b"SYNTH-W"  # fixed-length UTF-8 text, no JSON quotes
        assert fh.attrs.get_id("wheel").get_type().get_class() == h5py.h5t.STRING
        assert a["creep_scale"].dtype == "<f8"
        assert fh["material"].attrs["G"] == pytest.approx(8e10)
        assert fh["placement"].attrs["gauge"] == 1.435
        assert fh["grids"].attrs["note"] == b"synthetic analytic test table"
        entry = fh["manifest/pose/gap"].attrs
        assert list(entry["shape"]) == [5, 3, 3, 2] and entry["dtype"] == b"float64"
        assert fh["units/pose"].attrs["gap"] == b"m"
        assert not any(isinstance(v, str) and v[:1] in '"{[' for v in a.values())


def test_both_formats_give_back_the_same_attributes_and_checksums(tables):
    z, h = (fmt.read_root_attrs(tables[k]) for k in ("zarr", "hdf5"))
    differ = {"created", "attributes_sha256"}  # the time of writing, and its hash
    assert {k: v for k, v in z.items() if k not in differ} == {
        k: v for k, v in h.items() if k not in differ}
    for attrs in (z, h):
        assert fmt.attributes_sha256(attrs) == attrs["attributes_sha256"]
        assert attrs["complete"] is True and attrs["format_version"] == fmt.FORMAT_VERSION


VALUES = {
    "text": "S1002 é", "empty text": "", "int": -(2**62), "float": 1 / 3, "bool": False,
    "empty list": [], "ints": [0], "floats": [1.5, -2.0], "texts": ["fx", "", "mz"],
    "bools": [True, False],
    "nested": {"a": {"b": {"c": 1.0, "d": "x"}}, "e": []},
    "manifest": {"pose/gap": {"shape": [2, 3], "dtype": "float64", "sha256": "ab"},
                 "x": {"shape": [], "dtype": "str", "sha256": ""}},
    "units": {"pose/gap": "m", "creep/F": "1", "top": "rad"},
}


def test_native_hdf5_attributes_round_trip_exactly(tmp_path):
    import h5py

    with h5py.File(tmp_path / "a.h5", "w") as fh:
        write_attrs(fh, VALUES)
        write_attrs(fh, {"int": 7, "nested": {"z": True}})  # replaced, not merged
        got = read_attrs(fh, "a.h5", fmt.MAX_ATTRS_BYTES)
    want = {**VALUES, "int": 7, "nested": {"z": True}}
    assert got == want
    assert fmt.canonical_json(got) == fmt.canonical_json(want)  # 1/3, [] and [0] included


@pytest.mark.parametrize("value", [None, [1, 2.5], [[1]], {"a/b": 1}, "nul\0", {"": 1}])
def test_values_native_hdf5_cannot_hold_are_refused(tmp_path, value):
    import h5py

    with h5py.File(tmp_path / "a.h5", "w") as fh, pytest.raises((TypeError, ValueError)):
        write_attrs(fh, {"x": value})


def test_hdf5_dimension_scales_name_the_axes(tables):
    import h5py

    with h5py.File(tables["hdf5"], "r") as fh:
        gap, F = fh["pose/gap"], fh["creep/F"]
        assert [d.label for d in gap.dims] == list(fmt.POSE_DIMS)
        assert [d[0].name for d in gap.dims] == [f"/pose/{n}" for n in fmt.POSE_DIMS]
        assert [d[0].name for d in F.dims] == [f"/creep/{n}" for n in fmt.CREEP_DIMS]
        assert fh["pose/ty_eff"].is_scale and fh["creep/component"].is_scale
        assert fh["kalker/c22"].dims[0][0].name == "/kalker/log_ab"  # its own log_ab


def test_xarray_sees_coordinates_in_both_formats(tables):
    xr = pytest.importorskip("xarray")
    pytest.importorskip("h5netcdf")
    for kind, engine in (("zarr", "zarr"), ("hdf5", "h5netcdf")):
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # no phony_dim, no missing consolidated metadata
            pose = xr.open_dataset(tables[kind], engine=engine, group="pose")
            creep = xr.open_dataset(tables[kind], engine=engine, group="creep")
        assert pose.gap.dims == fmt.POSE_DIMS, kind
        assert set(fmt.POSE_DIMS) <= set(pose.coords), kind
        np.testing.assert_array_equal(pose.ty_eff.values, open_table(tables[kind]).ty_eff)
        assert list(creep.component.values) == list(fmt.CREEP_COMPONENTS), kind
        assert creep.F.sel(component="fy").dims == fmt.CREEP_DIMS[:4], kind
        assert pose.gap.attrs["units"] == "m", kind
        root = xr.open_dataset(tables[kind], engine=engine)
        assert root.attrs["Conventions"] == "CF-1.11", kind


def test_zarr_metadata_is_consolidated(tables):
    doc = json.loads((tables["zarr"] / "zarr.json").read_text())
    members = doc["consolidated_metadata"]["metadata"]
    assert "pose/gap" in members and "creep/component" in members
    assert doc["attributes"] == fmt.read_root_attrs(tables["zarr"])


def test_tables_of_another_format_version_are_refused_naming_the_version(tables, tmp_path):
    import shutil

    old = Path(shutil.copytree(tables["zarr"], tmp_path / "old.zarr"))
    doc = json.loads((old / "zarr.json").read_text())
    doc["attributes"]["format_version"] = fmt.FORMAT_VERSION - 1
    (old / "zarr.json").write_text(json.dumps(doc))
    with pytest.raises(TableError, match=rf"format_version {fmt.FORMAT_VERSION - 1} .*reads "
                                         rf"format_version {fmt.FORMAT_VERSION}"):
        open_table(old)
    import h5py  # an HDF5 table of format_version 2: every root attribute JSON text

    h5 = Path(shutil.copy(tables["hdf5"], tmp_path / "old.h5"))
    attrs = fmt.read_root_attrs(h5)
    with h5py.File(h5, "r+") as fh:
        for key, value in {**attrs, "format_version": 2}.items():
            (fh.attrs if key in fh.attrs else fh).pop(key)
            fh.attrs[key] = json.dumps(value)
    with pytest.raises(TableError, match=rf"format_version 2 .*older tablegen.*reads "
                                         rf"format_version {fmt.FORMAT_VERSION}"):
        open_table(h5)


def test_the_builders_table_has_flags_labels_and_every_attribute_documented(quick_table):
    import zarr

    root = zarr.open_group(str(quick_table), mode="r")
    valid = root["pose/valid"]
    assert valid.attrs["flag_values"] == [0, 1, 2]
    assert valid.attrs["flag_meanings"] == "no_contact contact continued"
    assert set(np.unique(valid[...])) <= {0, 1, 2}
    assert list(root["creep/component"][...]) == list(fmt.CREEP_COMPONENTS)
    attrs = fmt.read_root_attrs(quick_table)
    documented = set(re.findall(r"`([A-Za-z_0-9.]+)`", FORMAT_MD))
    names = set(attrs)
    for key in ("placement", "material", "fastsim", "grids", "grids.creep", "grids.pose"):
        record = attrs
        for part in key.split("."):
            record = record[part]
        names |= {f"{key}.{k}" for k in record}
    missing = sorted(n for n in names if n not in documented)
    assert not missing, f"root attributes not documented in docs/FORMAT.md: {missing}"
