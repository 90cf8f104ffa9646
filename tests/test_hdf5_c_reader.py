"""examples/hdf5_c/read_table.c: a C program reads an HDF5 table with the HDF5 C library alone
(issue 21) and prints what h5py and `lookup` read.

It needs the HDF5 C headers and library (Debian: libhdf5-dev, which gives h5cc). h5py's
wheels ship libhdf5 but no headers, and `make test` installs nothing outside the venv, so on a
machine without them the test skips, naming the package.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from lookup import format as fmt
from lookup import open_table
from tests.test_lookup_table import write_synthetic

SOURCE = Path(__file__).parent.parent / "examples" / "hdf5_c" / "read_table.c"


def _compile_command(out: Path) -> list[str]:
    """h5cc, else cc with pkg-config's flags for hdf5; skip when neither has HDF5."""
    flags = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", str(SOURCE), "-o", str(out)]
    if shutil.which("h5cc"):
        return ["h5cc", *flags]
    cc = shutil.which("cc") or shutil.which("gcc")
    pkg = shutil.which("pkg-config")
    if cc and pkg:
        probe = subprocess.run([pkg, "--cflags", "--libs", "hdf5"], capture_output=True,
                               text=True)
        if probe.returncode == 0:
            return [cc, *flags[:-3], *probe.stdout.split(), *flags[-3:]]
    pytest.skip("the HDF5 C library and headers are not installed (no h5cc, no pkg-config "
                "hdf5; Debian: apt-get install libhdf5-dev); h5py's wheel ships no headers")


@pytest.fixture(scope="module")
def reader(tmp_path_factory) -> Path:
    exe = tmp_path_factory.mktemp("c-reader") / "read_table"
    proc = subprocess.run(_compile_command(exe), capture_output=True, text=True,
                          cwd=exe.parent)  # h5cc leaves its object file in the working folder
    assert proc.returncode == 0, proc.stderr
    return exe


def test_the_c_program_prints_the_tables_attributes_and_node_geometry(reader, tmp_path):
    path = write_synthetic(tmp_path / "t.h5", "hdf5")
    table = open_table(path)
    node = (3, 2, 1)
    proc = subprocess.run([str(reader), str(path), *map(str, node)], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    lines = dict(line.split(" ", 1) for line in proc.stdout.splitlines())
    assert lines["format_version"] == str(fmt.FORMAT_VERSION)
    assert lines["wheel"] == table.attrs["wheel"] == "SYNTH-W"
    assert lines["rail"] == table.attrs["rail"]
    assert float(lines["G"]) == table.G
    assert lines["nodes"] == f"{table.ty_eff.size} {table.roll.size} {table.yaw.size} slots " \
                             f"{table.nslot}"
    u, roll, yaw = (float(v) for v in lines["ty_eff"].replace("roll", "").replace("yaw", "")
                    .split())
    assert (u, roll, yaw) == (table.ty_eff[node[0]], table.roll[node[1]], table.yaw[node[2]])
    assert float(lines["shear"]) == table.shear
    assert float(lines["ty"]) == u - table.shear * roll  # the node's pose
    slot0 = lines["slot"].split()
    got = dict(zip(slot0[1::2], slot0[2::2], strict=True))
    values = table.pose_values[(*node, 0)]
    assert got["valid"] == "1" and table.pose_valid[(*node, 0)]
    for name in ("gap", "gamma", "r"):  # %.17g: the same double, bit for bit
        assert float(got[name]) == values[fmt.POSE_FIELD_INDEX[name]], name
    assert np.isfinite(values[fmt.POSE_FIELD_INDEX["gamma"]])


def test_the_c_program_refuses_a_bad_index_and_a_missing_file(reader, tmp_path):
    path = write_synthetic(tmp_path / "t.h5", "hdf5")
    bad = subprocess.run([str(reader), str(path), "99", "0", "0"], capture_output=True,
                         text=True)
    assert bad.returncode == 1 and "outside 0..4" in bad.stderr
    missing = subprocess.run([str(reader), str(tmp_path / "none.h5"), "0", "0", "0"],
                             capture_output=True, text=True)
    assert missing.returncode == 2 and "cannot read" in missing.stderr
