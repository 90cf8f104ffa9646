"""Hostile inputs, tables and their metadata (issue 20, items 4, 7 and 8): an edited, malformed
or crafted table ends in one clear `lookup.TableError` at open, fast, never a traceback of
another type, a hang, an exhausted memory or a silently changed number; a poisoned or damaged
creep cache is never reused silently.

The tables are the small synthetic ones of tests/test_lookup_table.py (no build) and their
HDF5 twins; the creep-cache cases use crafted cache files and one tiny build.
"""

from __future__ import annotations

import copy
import json
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

from lookup import TableError, open_table
from lookup import format as fmt
from tests.test_lookup_table import write_synthetic


@pytest.fixture(scope="module")
def pristine(tmp_path_factory) -> dict[str, Path]:
    base = tmp_path_factory.mktemp("hostile-tables")
    return {"zarr": write_synthetic(base / "t.zarr"), "hdf5": write_synthetic(base / "t.h5",
                                                                              "hdf5")}


@pytest.fixture(scope="module")
def _zarr_scratch(pristine, tmp_path_factory) -> Path:
    import shutil

    return Path(shutil.copytree(pristine["zarr"], tmp_path_factory.mktemp("scratch") / "t.zarr"))


@pytest.fixture
def scratch(pristine, _zarr_scratch, tmp_path):
    """``scratch(storage)``: a copy of the pristine table to edit. zarr: one copy per module
    whose metadata files (all any test here edits) are restored after each test, cheaper than
    copying hundreds of chunk files per case; HDF5: a fresh copy of the file."""
    import shutil

    saved = {p: p.read_bytes() for p in _zarr_scratch.rglob("zarr.json")}

    def make(storage: str) -> Path:
        if storage == "zarr":
            return _zarr_scratch
        return Path(shutil.copy(pristine["hdf5"], tmp_path / "t.h5"))

    yield make
    for p, data in saved.items():
        p.write_bytes(data)


def _edit_attrs(path: Path, edit) -> None:
    """Apply ``edit(attrs) -> None`` to the root attributes as stored (zarr or HDF5)."""
    if path.is_dir():
        meta = path / "zarr.json"
        doc = json.loads(meta.read_text())
        edit(doc["attributes"])
        meta.write_text(json.dumps(doc))
        return
    import h5py

    from lookup.hdf5_attrs import read_attrs, write_attrs

    with h5py.File(path, "r+") as fh:
        attrs = read_attrs(fh, str(path), fmt.MAX_ATTRS_BYTES)
        before = copy.deepcopy(attrs)
        edit(attrs)
        for key in set(before) - set(attrs):
            del (fh.attrs if key in fh.attrs else fh)[key]
        write_attrs(fh, {k: v for k, v in attrs.items() if before.get(k, object()) != v})


def _scale(d: dict, key: str, f: float) -> None:
    d[key] = d[key] * f


# -- item 4: every root attribute is inside the integrity check ------------------------------
EDITS = {  # what a careless or hostile edit of the metadata looks like
    "material.G x1.12": lambda a: _scale(a["material"], "G", 1.12),
    "material.nu": lambda a: a["material"].update(nu=0.3),
    "creep_scale x0.66": lambda a: _scale(a, "creep_scale", 0.66),
    "creep_spin_exponent 0.5": lambda a: a.update(creep_spin_exponent=0.5),
    "creep_magnitude_exponent 0.75": lambda a: a.update(creep_magnitude_exponent=0.75),
    "creep_s_power 1": lambda a: a.update(creep_s_power=1.0),
    "creep_s_split 0": lambda a: a.update(creep_s_split=0),
    "creep_s_warp 0": lambda a: a.update(creep_s_warp=0.0),
    "placement.gauge 1440": lambda a: a["placement"].update(gauge=1.44),
    "wheel name": lambda a: a.update(wheel="S1002-worn"),
    "rail name": lambda a: a.update(rail="60E2"),
    "wheel_sha256": lambda a: a.update(wheel_sha256="f" * 64),
    "rail_sha256": lambda a: a.update(rail_sha256="e" * 64),
    "build_identity": lambda a: a.update(build_identity="0" * 64),
    "fastsim.nx": lambda a: a["fastsim"].update(nx=1),
    "units of pose/gap": lambda a: a["units"].update({"pose/gap": "mm"}),
    "manifest checksum": lambda a: a["manifest"]["pose/gap"].update(sha256="0" * 64),
    "sign_convention": lambda a: a.update(sign_convention="rail on wheel, z down"),
    "an attribute added": lambda a: a.update(note="harmless?"),
    "grids removed key": lambda a: a["grids"].pop("note"),
}


@pytest.mark.parametrize("storage", ["zarr", "hdf5"])
@pytest.mark.parametrize("edit", list(EDITS))
def test_an_edited_root_attribute_is_refused(scratch, storage, edit):
    path = scratch(storage)
    _edit_attrs(path, EDITS[edit])
    with pytest.raises(TableError, match="checksum|build_identity"):
        open_table(path)


def test_pristine_tables_open_and_their_identity_is_their_configuration(pristine):
    for path in pristine.values():
        t = open_table(path)
        assert t.attrs["build_identity"] == fmt.identity_of_attrs(t.attrs)
        assert t.attrs["attributes_sha256"] == fmt.attributes_sha256(t.attrs)


def test_an_edit_with_a_recomputed_attribute_checksum_still_fails_the_identity(scratch):
    """Whoever edits G and recomputes attributes_sha256 (but not build_identity) is caught by
    the identity check: the configuration attributes hash to build_identity."""
    path = scratch("zarr")

    def edit(a):
        a["material"]["G"] *= 1.12
        a["attributes_sha256"] = fmt.attributes_sha256(a)

    _edit_attrs(path, edit)
    with pytest.raises(TableError, match="build_identity"):
        open_table(path)


def test_verify_false_skips_the_checksums_as_documented(scratch):
    path = scratch("zarr")
    _edit_attrs(path, EDITS["sign_convention"])
    assert open_table(path, verify=False).attrs["sign_convention"].startswith("rail on wheel")


def test_build_identity_keys_are_the_build_configurations():
    from tablegen.profiles import load
    from tablegen.table.build import BuildConfig
    from tablegen.table.grid import QUICK_POSE

    fast = BuildConfig(wheel=load("S1002"), rail=load("UIC60"), pose=QUICK_POSE)
    exact = BuildConfig(wheel=load("S1002"), rail=load("UIC60"), pose=QUICK_POSE,
                        creep_model="exact")
    assert tuple(exact.describe()) == fmt.IDENTITY_ATTRS
    # a FASTSIM table has no exact solver grid (absent: `IDENTITY_DEFAULTS`)
    assert tuple(fast.describe()) == tuple(k for k in fmt.IDENTITY_ATTRS if k != "exact")
    for config in (fast, exact):
        assert config.identity() == fmt.identity_of_attrs(
            json.loads(json.dumps(config.describe())))


# -- item 8: malformed attributes are one TableError, never TypeError/AttributeError ----------
MALFORMED = {
    "manifest a list": lambda a: a.update(manifest=[]),
    "manifest entry a string": lambda a: a["manifest"].update({"pose/gap": "x"}),
    "manifest shape text": lambda a: a["manifest"]["pose/gap"].update(shape="abc"),
    "manifest shape of floats": lambda a: a["manifest"]["pose/gap"].update(shape=[1.5, 2]),
    "manifest dtype a number": lambda a: a["manifest"]["pose/gap"].update(dtype=8),
    "manifest sha256 missing": lambda a: a["manifest"]["pose/gap"].pop("sha256"),
    "material a list": lambda a: a.update(material=[1, 2]),
    "material.G text": lambda a: a["material"].update(G="8e10"),
    "material.G null": lambda a: a["material"].update(G=None),
    "material.G negative": lambda a: a["material"].update(G=-1.0),
    "material.G a bool": lambda a: a["material"].update(G=True),
    "creep_scale text": lambda a: a.update(creep_scale="3"),
    "creep_scale NaN": lambda a: a.update(creep_scale=float("nan")),
    "creep_scale a bool": lambda a: a.update(creep_scale=True),
    "creep_spin_exponent text": lambda a: a.update(creep_spin_exponent="0.75"),
    "creep_spin_exponent NaN": lambda a: a.update(creep_spin_exponent=float("nan")),
    "creep_spin_exponent 3": lambda a: a.update(creep_spin_exponent=3.0),
    "creep_spin_exponent missing": lambda a: a.pop("creep_spin_exponent"),
    "creep_magnitude_exponent 3": lambda a: a.update(creep_magnitude_exponent=3.0),
    "creep_s_power 0.5": lambda a: a.update(creep_s_power=0.5),
    "creep_s_power text": lambda a: a.update(creep_s_power="4/3"),
    "creep_s_split 2.5": lambda a: a.update(creep_s_split=2.5),
    "creep_s_split -1": lambda a: a.update(creep_s_split=-1),
    "creep_s_split missing": lambda a: a.pop("creep_s_split"),
    "creep_s_warp 5": lambda a: a.update(creep_s_warp=5.0),
    "creep_s_warp text": lambda a: a.update(creep_s_warp="2"),
    "creep_s_warp missing": lambda a: a.pop("creep_s_warp"),
    "placement a number": lambda a: a.update(placement=1.435),
    "placement.gauge text": lambda a: a["placement"].update(gauge="1435 mm"),
    "grids a list": lambda a: a.update(grids=[]),
    "fastsim null": lambda a: a.update(fastsim=None),
    "units a string": lambda a: a.update(units="SI"),
    "wheel a number": lambda a: a.update(wheel=7),
    "format_version text": lambda a: a.update(format_version=str(fmt.FORMAT_VERSION)),
    "complete text": lambda a: a.update(complete="true"),
    "build_identity missing": lambda a: a.pop("build_identity"),
    "attributes_sha256 a list": lambda a: a.update(attributes_sha256=[]),
    "manifest path outside the table": lambda a: a["manifest"].update(
        {"../../outside": a["manifest"]["pose/gap"]}),
    "manifest path absolute": lambda a: a["manifest"].update(
        {"/etc/x": a["manifest"]["pose/gap"]}),
}


#: Edits the native HDF5 attributes cannot even store (a null, a list of mixed types, a
#: manifest entry that is not a group, a name with "/" or ".."): `write_attrs` refuses them.
UNSTORABLE_IN_HDF5 = ("material.G null", "fastsim null", "manifest shape of floats",
                      "manifest entry a string", "manifest path outside the table",
                      "manifest path absolute")


@pytest.mark.parametrize("verify", [True, False], ids=["verify", "no-verify"])
@pytest.mark.parametrize("storage", ["zarr", "hdf5"])
@pytest.mark.parametrize("case", list(MALFORMED))
def test_malformed_attributes_are_one_table_error(scratch, storage, case, verify):
    path = scratch(storage)
    if storage == "hdf5" and case in UNSTORABLE_IN_HDF5:  # no native HDF5 attribute holds it
        with pytest.raises((TypeError, ValueError), match="table attribute|cannot name"):
            _edit_attrs(path, MALFORMED[case])
        return
    _edit_attrs(path, MALFORMED[case])
    with pytest.raises(TableError):
        open_table(path, verify=verify)


@pytest.mark.parametrize("text", ['{"zarr_format": 3, "node_type": "group", "attributes": []}',
                                  "[1, 2, 3]", "{not json", '"a string"', "[" * 100_000])
def test_malformed_group_metadata_is_one_table_error(scratch, text):
    path = scratch("zarr")
    (path / "zarr.json").write_text(text)
    with pytest.raises(TableError):
        open_table(path)


def test_huge_group_metadata_is_refused_without_reading_it(scratch):
    path = scratch("zarr")
    with open(path / "zarr.json", "r+b") as fh:
        fh.truncate(fmt.MAX_ATTRS_BYTES + 1)  # sparse: no disk used
    with pytest.raises(TableError, match="bytes"):
        open_table(path)


# -- item 7: declared metadata checked before any data is read --------------------------------
def _edit_array_meta(path: Path, name: str, edit) -> None:
    meta = path.joinpath(*name.split("/"), "zarr.json")
    doc = json.loads(meta.read_text())
    edit(doc)
    meta.write_text(json.dumps(doc))


def _set_manifest_shape(path: Path, name: str, shape: list[int], dtype: str | None = None):
    def edit(a):
        a["manifest"][name]["shape"] = shape
        if dtype:
            a["manifest"][name]["dtype"] = dtype
        a["attributes_sha256"] = fmt.attributes_sha256(a)  # a thorough forger

    _edit_attrs(path, edit)


def _opens_refused_fast(path: Path, match: str, seconds: float = 5.0) -> None:
    t0 = time.perf_counter()
    with pytest.raises(TableError, match=match):
        open_table(path)
    assert time.perf_counter() - t0 < seconds


def test_declared_shape_unlike_the_manifest_is_refused_before_reading(scratch):
    """The issue's case: pose/gap declared at 2 GB while the manifest says the real shape."""
    path = scratch("zarr")
    shape = json.loads((path / "pose/gap/zarr.json").read_text())["shape"]
    big = [250_000_000 // int(np.prod(shape[1:])), *shape[1:]]  # 2 GB of float64
    _edit_array_meta(path, "pose/gap", lambda d: d.update(shape=big))
    _opens_refused_fast(path, "declares shape")


def test_a_consistent_40_gib_declaration_is_refused_before_reading(scratch):
    path = scratch("zarr")
    shape = [900_000, 1000, 1000, 9, 3]  # every axis within its limit, 2e17 bytes in all
    _edit_array_meta(path, "creep/F", lambda d: d.update(shape=shape))
    _set_manifest_shape(path, "creep/F", shape)
    _opens_refused_fast(path, "creep/F")


def test_a_consistent_declaration_larger_than_memory_is_refused(scratch):
    """Every pose array declared (and the manifest forged) consistently at 10^5 x 10^3 x 10
    nodes, one chunk each: within every per-axis limit, but terabytes in all: refused from
    the declarations against the memory available, before any chunk is read."""
    path = scratch("zarr")
    manifest = fmt.read_root_attrs(path)["manifest"]
    dims = {"ty_eff": 100_000, "roll": 1000, "yaw": 10}
    shapes = {}
    for name in manifest:
        spec = fmt.ARRAY_SPECS.get(name)
        if name.startswith("pose/") and name != "pose/slot":
            shapes[name] = [dims.get(d, n) for d, n in zip(spec.dims, manifest[name]["shape"],
                                                           strict=True)]
    for name, shape in shapes.items():
        _edit_array_meta(path, name, lambda d, shape=shape: d.update(
            shape=shape, chunk_grid={"name": "regular",
                                     "configuration": {"chunk_shape": shape}}))

    def edit(a):
        for name, shape in shapes.items():
            a["manifest"][name]["shape"] = shape
        a["attributes_sha256"] = fmt.attributes_sha256(a)

    _edit_attrs(path, edit)
    _opens_refused_fast(path, "GiB available")


def test_one_element_chunks_of_a_large_array_are_refused(pristine, tmp_path):
    """The issue's case: an array of 10^7 elements in chunks of one (`open_table` still running
    after 180 s at 5.3 GB) is refused from its declaration, in milliseconds."""
    import shutil

    path = Path(shutil.copytree(pristine["zarr"], tmp_path / "t.zarr"))
    (path / "extra").mkdir()
    (path / "extra" / "zarr.json").write_text(
        '{"zarr_format": 3, "node_type": "group", "attributes": {}}')
    doc = json.loads((path / "pose" / "ty_eff" / "zarr.json").read_text())
    n = 10_000_000
    doc.update(shape=[n], dimension_names=["x"],
               chunk_grid={"name": "regular", "configuration": {"chunk_shape": [1]}})
    (path / "extra" / "x").mkdir()
    (path / "extra" / "x" / "zarr.json").write_text(json.dumps(doc))

    def edit(a):
        a["manifest"]["extra/x"] = {"shape": [n], "dtype": "float64", "sha256": "0" * 64}
        a["attributes_sha256"] = fmt.attributes_sha256(a)

    _edit_attrs(path, edit)
    _opens_refused_fast(path, "10000000 chunks of 1 elements")


def test_one_element_chunks_of_a_small_array_are_a_table_error(scratch):
    """Below the chunk-count limit a re-declared chunking is read, and fails as a TableError
    (the stored chunks do not have the declared shape)."""
    path = scratch("zarr")
    shape = fmt.read_root_attrs(path)["manifest"]["creep/F"]["shape"]
    _edit_array_meta(path, "creep/F", lambda d: d.update(
        chunk_grid={"name": "regular", "configuration": {"chunk_shape": [1] * len(shape)}}))
    _opens_refused_fast(path, "creep/F")


@pytest.mark.parametrize("dtype", ["int8", "float32", "bool", "uint64"])
def test_an_array_of_the_wrong_dtype_is_refused(scratch, dtype):
    path = scratch("zarr")
    _edit_array_meta(path, "pose/gamma", lambda d: d.update(data_type=dtype, fill_value=0))
    _set_manifest_shape(path, "pose/gamma", fmt.read_root_attrs(path)["manifest"]["pose/gamma"]
                        ["shape"], dtype)
    _opens_refused_fast(path, "dtype")


def test_too_many_slots_or_inconsistent_axes_are_refused(scratch):
    path = scratch("zarr")
    shape = fmt.read_root_attrs(path)["manifest"]["pose/a1"]["shape"]
    wrong = [shape[0] + 1, *shape[1:]]
    _edit_array_meta(path, "pose/a1", lambda d: d.update(shape=wrong))
    _set_manifest_shape(path, "pose/a1", wrong)
    _opens_refused_fast(path, "along 'ty_eff'")


def test_crafted_hdf5_dataset_is_refused_without_a_memory_error(scratch):
    """An HDF5 dataset declared at 40 GB (allocated lazily by HDF5: no disk used), the
    manifest forged to agree: refused from the declaration, no MemoryError."""
    import h5py

    path = scratch("hdf5")
    with h5py.File(path, "r+") as fh:
        del fh["creep/F"]
        fh.create_dataset("creep/F", shape=(900_000, 1000, 1000, 9, 3), dtype="f8",
                          chunks=(1, 10, 10, 9, 3))
    _set_manifest_shape(path, "creep/F", [900_000, 1000, 1000, 9, 3])
    _opens_refused_fast(path, "creep/F")


def test_a_group_where_an_array_should_be_is_refused(scratch):
    import h5py

    path = scratch("hdf5")
    with h5py.File(path, "r+") as fh:
        del fh["pose/r"]
        fh.create_group("pose/r")
    _opens_refused_fast(path, "not an array")


# -- item 4: the creep cache ------------------------------------------------------------------
def _cache_file(tmp_path: Path) -> tuple[Path, np.ndarray]:
    from tablegen.table.output import creep_cache_entry

    cache = tmp_path / ".creep-cache" / "0123456789abcdef.npz"
    cache.parent.mkdir()
    F = np.random.default_rng(0).uniform(-1, 1, (2, 3, 2, 3, 3))
    np.savez(cache, **creep_cache_entry(F, cache.stem))
    return cache, F


def test_a_valid_creep_cache_entry_is_reused(tmp_path):
    from tablegen.table.output import read_creep_cache

    cache, F = _cache_file(tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        np.testing.assert_array_equal(read_creep_cache(cache, cache.stem, (2,)), F)


POISON = {
    "F x1.01, no key (the issue's poisoned cache)":
        lambda c, F: np.savez(c, F=F * 1.01),
    "F x1.01, old checksum": lambda c, F: np.savez(
        c, F=F * 1.01, key=np.array(c.stem), sha256=np.array(fmt.array_sha256(F))),
    "another key": lambda c, F: np.savez(
        c, F=F, key=np.array("fedcba9876543210"), sha256=np.array(fmt.array_sha256(F))),
    "another shape": lambda c, F: np.savez(
        c, F=F[:1], key=np.array(c.stem), sha256=np.array(fmt.array_sha256(F[:1]))),
    "bit flipped": lambda c, F: c.write_bytes(
        bytes(b ^ 0xFF if i == len(c.read_bytes()) // 2 else b
              for i, b in enumerate(c.read_bytes()))),
    "truncated": lambda c, F: c.write_bytes(c.read_bytes()[:100]),
    "empty": lambda c, F: c.write_bytes(b""),
    "a pickle inside": lambda c, F: np.savez(c, F=np.array([{"x": 1}], dtype=object),
                                             key=np.array(c.stem), sha256=np.array("0")),
}


@pytest.mark.parametrize("case", list(POISON))
def test_a_poisoned_or_damaged_creep_cache_is_refused_with_a_warning(tmp_path, case):
    from tablegen.table.output import read_creep_cache

    cache, F = _cache_file(tmp_path)
    POISON[case](cache, F)
    with pytest.warns(RuntimeWarning, match="creep cache .* ignored and recomputed"):
        assert read_creep_cache(cache, cache.stem, (2,)) is None
    assert not cache.exists()  # removed: the build stores a fresh one


def test_a_build_recomputes_a_poisoned_creep_cache(tmp_path):
    """The issue's case end to end: the next build neither reuses F x 1.01 nor crashes; it
    warns, recomputes, and stores a valid entry again."""
    from tablegen.table.build import build, creep_cache_path
    from tablegen.table.output import read_creep_cache

    config = _tiny_config()
    build(config, tmp_path / "a.zarr", progress=False)
    cache = creep_cache_path(config, tmp_path)
    with np.load(cache) as z:
        good = z["F"]
    np.savez(cache, F=good * 1.01)  # a valid npz, values altered, no key or checksum
    with pytest.warns(RuntimeWarning, match="ignored and recomputed"):
        summary = build(config, tmp_path / "b.zarr", progress=False)
    assert summary.tasks_reused == 0
    np.testing.assert_array_equal(open_table(tmp_path / "b.zarr").F,
                                  open_table(tmp_path / "a.zarr").F)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the fresh entry is valid: the next build reuses it
        np.testing.assert_array_equal(read_creep_cache(cache, cache.stem, (2,)), good)


def _tiny_config():
    from tablegen.profiles import load
    from tablegen.table.build import BuildConfig
    from tablegen.table.grid import Axis, CreepGrid, PoseGrid

    return BuildConfig(
        wheel=load("S1002"), rail=load("UIC60"),
        pose=PoseGrid(Axis("ty", -1e-3, 1e-3, 1e-3), Axis("roll", 0, 0, 1), Axis("yaw", 0, 0, 1)),
        creep=CreepGrid(n_ab=2, n_s=3, n_t=2, n_sigma=3), nx=8, ny=8, wheelset_y_step=1e-3)


def test_huge_array_metadata_is_refused_without_reading_it(scratch):
    path = scratch("zarr")
    with open(path / "pose" / "gap" / "zarr.json", "r+b") as fh:
        fh.truncate(fmt.MAX_ATTRS_BYTES + 1)  # sparse
    _opens_refused_fast(path, "bytes of metadata")


def test_a_creep_cache_folder_that_cannot_be_written_costs_a_warning_only(tmp_path):
    """`.creep-cache` taken by a regular file: storing the cache at the end of a build warns
    (the cache is an optimisation) instead of a traceback after all the work."""
    from tablegen.table.build import _store_creep, creep_cache_path

    config = _tiny_config()
    (tmp_path / ".creep-cache").write_text("not a folder")
    work = tmp_path / "t.zarr.work"
    work.mkdir()
    for i in range(config.creep.n_ab):
        np.savez(work / f"creep_{i:04d}.npz", F=np.zeros((3, 2, 3, 3)))
    with pytest.warns(RuntimeWarning, match="not stored"):
        _store_creep(creep_cache_path(config, tmp_path), config, work)
    assert (tmp_path / ".creep-cache").read_text() == "not a folder"


# -- item 9: huge finite creepages ------------------------------------------------------------
@pytest.mark.parametrize("u", [(1e308, 1e308, 1e308), (1e308, 1e308, 0.0), (-1e308, 1e308, 0.0),
                               (1e308, 0.0, 1e308)])
def test_huge_finite_creepages_are_the_full_sliding_limit_not_nan(pristine, u):
    """Table.creep(1.0, 1e308, 1e308, 1e308) returned NaN with the outside flag False: a
    silent wrong number. Huge finite creepages are full sliding in their direction: the same
    result as the infinite creepages of the same signs and ratios."""
    from lookup.similarity import creep_coordinates

    s, t, sigma, _, _ = creep_coordinates(*u, 1.0, (3.0, 0.75, 1.0, 4.0 / 3.0, 0.4, 2.0))
    assert np.isfinite([s, t, sigma]).all()
    table = open_table(pristine["zarr"])
    got = table.creep(1.0, *u)
    limit = [np.copysign(np.inf, v) if v != 0 else 0.0 for v in u]  # equal magnitudes
    want = table.creep(1.0, *limit)
    assert np.isfinite([got.fx, got.fy, got.mz]).all()
    np.testing.assert_allclose([got.fx, got.fy, got.mz], [want.fx, want.fy, want.mz],
                               rtol=1e-12)
