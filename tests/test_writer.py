"""tablegen.table.writer.TableWriter: layout, manifest, completion marker, kill -9 and rewrite."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from lookup import TableError, open_table
from lookup import format as fmt
from tablegen.table.output import TableExistsError
from tablegen.table.writer import TableWriter
from tests.test_lookup_table import root_attrs, write_synthetic

DATA = np.arange(6 * 4 * 3, dtype=np.float64).reshape(6, 4, 3) * 0.5

# A child process writes two of the three chunks of an array and part of the third, then is
# killed (SIGKILL, no cleanup, nothing flushed). The writer keeps no progress record and does
# not reopen a table: the parent writes the table anew (force), as the builder does when it
# assembles its finished tasks.
CHILD = textwrap.dedent(
    """
    import os, signal, sys
    import numpy as np
    from tablegen.table.writer import TableWriter
    from tests.test_lookup_table import root_attrs
    path, kind = sys.argv[1], sys.argv[2]
    data = np.arange(6 * 4 * 3, dtype=np.float64).reshape(6, 4, 3) * 0.5
    w = TableWriter.create(path, fmt=kind, attrs=root_attrs())
    w.require_array("pose/x", data.shape, "f8", (2, 4, 3), ("ty", "roll", "yaw"), "m", "x")
    for i in range(2):
        w.write("pose/x", (slice(2 * i, 2 * i + 2),), data[2 * i : 2 * i + 2])
    w.write("pose/x", (slice(4, 5),), -1.0)  # half of the last chunk, and wrong
    os.kill(os.getpid(), signal.SIGKILL)
    """
)


def _finish(w):
    w.require_array("pose/x", DATA.shape, "f8", (2, 4, 3), ("ty", "roll", "yaw"), "m", "x")
    for i in range(3):
        w.write("pose/x", (slice(2 * i, 2 * i + 2),), DATA[2 * i : 2 * i + 2])
    w.finalize()


def _stored(path, kind):
    """pose/x as it is on disk, or None when the array is not there."""
    if kind == "zarr":
        import zarr

        root = zarr.open_group(str(path), mode="r", use_consolidated=False)
        return root["pose/x"][...] if "pose/x" in root else None
    import h5py

    with h5py.File(path, "r") as fh:
        return fh["pose/x"][...] if "pose/x" in fh else None


@pytest.mark.parametrize("kind,suffix", [("zarr", ".zarr"), ("hdf5", ".h5")])
def test_killed_writer_leaves_a_refused_table_rewritten_to_the_uninterrupted_one(tmp_path, kind,
                                                                               suffix):
    path = tmp_path / f"k{suffix}"
    proc = subprocess.run([sys.executable, "-c", CHILD, str(path), kind],
                          cwd=Path(__file__).parent.parent, capture_output=True, text=True)
    assert proc.returncode == -9, proc.stderr
    assert not fmt.is_complete(path)
    with pytest.raises(TableError, match="incomplete"):
        open_table(path)
    killed = _stored(path, kind)
    if kind == "zarr":  # zarr stores each chunk when it is assigned: the first two survive
        np.testing.assert_array_equal(killed[:4], DATA[:4])
        assert np.all(killed[4] == -1.0) and np.all(np.isnan(killed[5]))
    else:  # HDF5 data not flushed before the kill may be lost, the whole array included
        assert killed is None or not np.array_equal(killed, DATA)
    with pytest.raises(TableExistsError, match="an incomplete table exists"):
        TableWriter.create(path, fmt=kind, attrs=root_attrs())
    _finish(TableWriter.create(path, fmt=kind, attrs=root_attrs(), force=True))
    ref = tmp_path / f"ref{suffix}"
    _finish(TableWriter.create(ref, fmt=kind, attrs=root_attrs()))
    got, want = fmt.read_root_attrs(path), fmt.read_root_attrs(ref)
    assert got["complete"] is True
    assert got["manifest"]["pose/x"] == want["manifest"]["pose/x"]
    assert got["manifest"]["pose/x"]["sha256"] == fmt.array_sha256(DATA)
    np.testing.assert_array_equal(_stored(path, kind), DATA)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([path.name, ref.name])
    with pytest.raises(TableError, match="a complete table exists"):
        TableWriter.create(path, fmt=kind, attrs=root_attrs())


def test_manifest_and_units_cover_every_array(tmp_path):
    path = write_synthetic(tmp_path / "m.zarr")
    attrs = fmt.read_root_attrs(path)
    import zarr

    root = zarr.open_group(str(path), mode="r", use_consolidated=False)
    arrays = {n: a for n, a in root.members(max_depth=None) if isinstance(a, zarr.Array)}
    assert set(attrs["manifest"]) == set(arrays)
    for name, arr in arrays.items():
        assert attrs["manifest"][name]["sha256"] == fmt.array_sha256(arr[...]), name
        assert attrs["units"][name] == arr.attrs["units"]
    assert tuple(root["pose/gamma"].metadata.dimension_names) == fmt.POSE_DIMS
    assert root["pose/gamma"].compressors  # compressed (zarr default codecs)
    assert attrs["format"] == fmt.FORMAT_NAME and attrs["format_version"] == fmt.FORMAT_VERSION


def test_hdf5_layout_is_chunked_compressed_and_named(tmp_path):
    import h5py

    path = write_synthetic(tmp_path / "l.h5", "hdf5")
    with h5py.File(path, "r") as fh:
        d = fh["pose/gamma"]
        assert d.compression == "gzip" and d.shuffle and d.chunks == (2, 2, 3, 2)
        assert [n.decode() for n in d.attrs["dimension_names"]] == list(fmt.POSE_DIMS)
        assert d.attrs["units"] == b"rad"  # fixed-length UTF-8 text: bytes in h5py
        assert fh["placement"].attrs["gauge"] == 1.435


def test_require_array_is_idempotent_and_checks_the_grid(tmp_path):
    path = tmp_path / "r.zarr"
    w = TableWriter.create(path, attrs=root_attrs())
    w.require_array("pose/x", (4,), "f8", (2,), ("ty",), "m", "x")
    w.write("pose/x", (slice(0, 2),), [1.0, 2.0])
    w.require_array("pose/x", (4,), "f8", (2,), ("ty",), "m", "x")
    with pytest.raises(TableError, match="exists with shape"):
        w.require_array("pose/x", (5,), "f8", (2,), ("ty",), "m", "x")


def test_bad_writer_input_is_refused(tmp_path):
    with pytest.raises(ValueError, match="fmt='netcdf'"):
        TableWriter.create(tmp_path / "a", fmt="netcdf", attrs={})
    with pytest.raises(ValueError, match="set by the writer"):
        TableWriter.create(tmp_path / "a.zarr", attrs={"complete": True})
    (tmp_path / "dir").mkdir()
    with pytest.raises(TableError, match="not a zarr"):
        TableWriter.create(tmp_path / "dir", force=True)
    w = TableWriter.create(tmp_path / "b.zarr", attrs={"wheel": "W"})
    with pytest.raises(TableError, match="cannot finalize.*rail"):
        w.finalize()
    with pytest.raises(ValueError, match="differ in length"):
        w.require_array("pose/y", (3, 2), "f8", (3,), ("ty",), "m", "y")


def test_force_replaces_a_complete_table(tmp_path):
    path = write_synthetic(tmp_path / "f.zarr")
    with pytest.raises(TableExistsError):
        TableWriter.create(path, attrs=root_attrs())
    w = TableWriter.create(path, attrs=root_attrs(), force=True)
    assert w.attrs["complete"] is False and not fmt.is_complete(path)
