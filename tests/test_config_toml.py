"""The build configuration as TOML (`tablegen.cli.config`): `info --toml` -> `build --config`
rebuilds the same table, command-line options override the file, bad files are refused naming
the file and the key."""

from __future__ import annotations

import re
import shutil
import tomllib

import pytest
from click.testing import CliRunner

from lookup import open_table
from tablegen.cli import main
from tablegen.cli.config import config_toml
from tablegen.contact.placement import Placement
from tablegen.mechanics.direct import Material
from tablegen.profiles import LIBRARY_DIR, load
from tablegen.table.build import BuildConfig
from tablegen.table.grid import QUICK_CREEP, QUICK_POSE, Axis, CreepGrid, PoseGrid
from tablegen.units import MM, MRAD


def _run(*args: str):
    return CliRunner().invoke(main, [str(a) for a in args])


def _printed(*args) -> tuple[dict, str]:
    """`tablegen build ARGS --print-config`: (the TOML read back, its build_identity)."""
    res = _run("build", *args, "--print-config")
    assert res.exit_code == 0, res.output
    ident = re.search(r"^# build_identity ([0-9a-f]{64})$", res.output, re.M)
    return tomllib.loads(res.output), ident.group(1)


def _quick() -> BuildConfig:
    return BuildConfig(wheel=load("S1002"), rail=load("UIC60"), pose=QUICK_POSE,
                       creep=QUICK_CREEP)


def _unusual() -> BuildConfig:
    """Every setting away from its default, SI values made in the library (not by the CLI)."""
    return BuildConfig(
        wheel=load("S1002"), rail=load("UIC60"),
        placement=Placement(gauge=1.437, flange_back=1.358, inclination=1 / 20, r0=0.445,
                            gauge_depth=0.015),
        pose=PoseGrid(ty=Axis("ty", -3.3 * MM, 2.7 * MM, 0.3 * MM),
                      roll=Axis("roll", 0.0, 0.0, 1.0),
                      yaw=Axis("yaw", -2 * MRAD, 2 * MRAD, MRAD / 3)),
        creep=CreepGrid(ab_min=0.05, ab_max=20.0, n_ab=7, n_s=11, n_t=5, n_sigma=7, scale=2.5),
        material=Material(E=205e9, nu=0.3), scheme="kalker", bound="elliptic", nx=128, ny=32,
        max_contacts=3, wheelset_y_step=0.25e-3, creep_model="exact", exact_nx=8, exact_ny=12)


@pytest.mark.parametrize("make", [_quick, _unusual])
def test_the_toml_of_a_configuration_builds_the_same_configuration(tmp_path, make):
    config = make()
    path = tmp_path / "b.toml"
    path.write_text(config_toml(config.describe()))
    data, ident = _printed("--config", path)
    assert ident == config.identity()
    assert data == tomllib.loads(path.read_text())  # the same settings, written the same way
    assert data["gauge"] == (1435.0 if make is _quick else 1437.0)  # the CLI's units: mm


def test_quick_on_the_command_line_is_the_quick_configuration():
    data, ident = _printed("S1002", "UIC60", "--quick")
    assert ident == _quick().identity()
    assert (data["ty"], data["yaw"], data["creep-grid"]) == ("-9:9:1", "-10:10:10", "5x9x5x9")


def test_the_command_line_overrides_the_file(tmp_path):
    path = tmp_path / "b.toml"
    path.write_text('wheel = "S1002"\nrail = "UIC60"\nyoung = 205\npoisson = 0.3\n'
                    'ty = "-2:2:1"\ncreep-grid = "7x9x5x9"\nmax-contacts = 3\n')
    data, _ = _printed("--config", path, "--young", "190", "--max-contacts", "2")
    assert (data["young"], data["poisson"], data["max-contacts"]) == (190.0, 0.3, 2)
    assert (data["ty"], data["creep-grid"]) == ("-2:2:1", "7x9x5x9")
    data, _ = _printed("--config", path, "--quick")  # --quick given: the quick grids
    assert (data["ty"], data["creep-grid"], data["young"]) == ("-9:9:1", "5x9x5x9", 205.0)


def test_info_toml_rebuilds_the_table(tmp_path, quick_table):
    res = _run("info", quick_table, "--toml")
    assert res.exit_code == 0, res.output
    path = tmp_path / "b.toml"
    path.write_text(res.output)
    _, ident = _printed("--config", path)
    assert ident == open_table(quick_table).attrs["build_identity"]
    # the build itself agrees: a resume of the same configuration has nothing to do...
    table = tmp_path / "t.zarr"
    shutil.copytree(quick_table, table)
    res = _run("build", "--config", path, "--out", table, "--resume")
    assert res.exit_code == 0 and "already complete" in res.output, res.output
    # ...and an option given on the command line wins over the file
    res = _run("build", "--config", path, "--out", table, "--resume", "--young", "205")
    assert res.exit_code == 1 and "differs in: material" in res.output, res.output


@pytest.mark.parametrize("text,message", [
    ('wheel = "S1002"\nyung = 205\n', r"b\.toml: unknown key 'yung' \(did you mean 'young'\?\)"),
    ("young = \"205\"\n", r"b\.toml: young = '205': expected a number"),
    ("max-contacts = 2.5\n", r"b\.toml: max-contacts = 2\.5: expected an integer"),
    ("young = 1e6\n", r"b\.toml: young = 1000000\.0: 1000000\.0 is not in the range"),
    ('ty = "3:1:1"\n', r"b\.toml: ty = '3:1:1': --ty: inverted range"),
    ('gauge-depth = "14"\n', r"b\.toml: gauge-depth = '14': expected a number"),
    ('fastsim-scheme = "euler"\n', r"b\.toml: fastsim-scheme = 'euler': expected midpoint or"),
    ("creep-spin-exponent = 2.5\n", r"b\.toml: creep-spin-exponent = 2\.5: expected a number "
                                   r"in \[0, 2\]"),
    ('out = "t.zarr"\n', r"b\.toml: 'out' is not part of the build configuration: give --out"),
    ("[material]\nyoung = 205\n", r"b\.toml: \[material\]: the file is one flat table"),
    ("young = \n", r"b\.toml: not valid TOML"),
])
def test_a_bad_file_is_refused_naming_the_file_and_the_key(tmp_path, text, message):
    path = tmp_path / "b.toml"
    path.write_text(text)
    res = _run("build", "S1002", "UIC60", "--config", path, "--out", tmp_path / "t.zarr")
    assert res.exit_code == 1, res.output
    assert re.search(message, res.output), res.output
    assert not (tmp_path / "t.zarr").exists()


def test_a_profile_of_other_content_than_the_files_checksum_is_refused(tmp_path):
    path = tmp_path / "b.toml"
    path.write_text(f'wheel = "S1002"\nrail = "UIC60"\nwheel-sha256 = "{"0" * 64}"\n'
                    "quick = true\n")
    res = _run("build", "--config", path, "--out", tmp_path / "t.zarr")
    assert res.exit_code == 1, res.output
    assert re.search(r"b\.toml: wheel 'S1002' has sha256 .* the file's wheel-sha256 is 0000",
                     res.output), res.output
    assert not (tmp_path / "t.zarr").exists()
    data, _ = _printed("S1002", "--config", path)  # a wheel of the command line: not checked
    assert data["wheel-sha256"] == load("S1002").sha256


def test_a_profile_file_beside_the_toml_file_is_found(tmp_path):
    rail = LIBRARY_DIR / "MBench_UIC60_v3.prr"
    folder = tmp_path / "job"
    folder.mkdir()
    shutil.copy(rail, folder / "my_rail.prr")
    (folder / "b.toml").write_text('wheel = "S1002"\nrail = "my_rail.prr"\nquick = true\n')
    data, _ = _printed("--config", folder / "b.toml")  # from another working directory
    assert data["rail-sha256"] == load(str(rail), kind="rail").sha256
