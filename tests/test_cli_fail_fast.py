"""Argument errors are refused before the builder and numba are imported (in well under 3 s)."""

import subprocess
import sys

import pytest

_CODE = """
import sys
from tablegen.cli import main
try:
    main({args!r}, standalone_mode=False)
except Exception as exc:
    print(type(exc).__name__, exc)
heavy = sorted(m for m in ('numba', 'tablegen.table.build', 'lookup.kernels') if m in sys.modules)
print('heavy', heavy)
"""


@pytest.mark.parametrize("args, message", [
    (["build", "S1002", "NOPE"], "no profile named 'NOPE'"),
    (["build", "S1002", "UIC60", "--ty", "5:1:0.1"], "inverted range"),
    (["build", "S1002", "UIC60", "--inclination", "1:0"], "expected a ratio"),
])
def test_build_refuses_bad_arguments_without_loading_the_builder(args, message, tmp_path):
    res = subprocess.run([sys.executable, "-c", _CODE.format(args=args)], capture_output=True,
                         text=True, cwd=tmp_path)
    assert message in res.stdout, res.stdout + res.stderr
    assert "heavy []" in res.stdout, res.stdout


def test_build_refuses_an_existing_table_without_loading_the_builder(tmp_path):
    out = tmp_path / "t.zarr"
    out.mkdir()
    (out / "zarr.json").write_text('{"zarr_format": 3, "node_type": "group", "attributes": {}}')
    args = ["build", "S1002", "UIC60", "--quick", "--out", str(out)]
    res = subprocess.run([sys.executable, "-c", _CODE.format(args=args)], capture_output=True,
                         text=True, cwd=tmp_path)
    assert "an incomplete table exists" in res.stdout, res.stdout + res.stderr
    assert "heavy []" in res.stdout, res.stdout


@pytest.mark.parametrize("option, text", [("--roll", "-1:1:1e-300"), ("--ty", "-12:12:1e-9"),
                                          ("--ty", "-12:12:1e-7")])
def test_a_step_in_the_wrong_unit_is_refused_before_anything_is_allocated(option, text,
                                                                           tmp_path):
    # these once allocated 179 GiB (MemoryError) or 3.9 GB just to count the nodes
    args = ["build", "S1002", "UIC60", option, text, "--out", str(tmp_path / "t.zarr")]
    res = subprocess.run([sys.executable, "-c", _CODE.format(args=args)], capture_output=True,
                         text=True, cwd=tmp_path)
    assert f"{option} '{text}'" in res.stdout and "nodes per axis" in res.stdout, res.stdout
    assert "heavy []" in res.stdout and list(tmp_path.iterdir()) == [], res.stdout
