"""Hostile inputs, the command line (issue 20, items 8 and 9): options that contradict each
other, outputs that cannot be written, resumes of what is not this build's; every case is one
line `Error: ...` (exit 1) before any work, never a traceback, a lost file or a kept wrong
table."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from lookup import format as fmt
from tablegen.cli import main
from tests.test_lookup_table import write_synthetic

QUICK = ["--quick", "--workers", "1", "--no-progress"]


def _one_line_error(args: list[str], *wanted: str, seconds: float = 10.0) -> str:
    t0 = time.perf_counter()
    res = CliRunner().invoke(main, args)
    assert time.perf_counter() - t0 < seconds, "refused only after the work"
    assert res.exit_code == 1, res.output
    assert isinstance(res.exception, SystemExit), res.exception
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("Error: "), res.output
    for w in wanted:
        assert w in lines[0], res.output
    return lines[0]


def _no_debris(folder: Path, expected: set[str]) -> None:
    assert {p.name for p in folder.iterdir()} == expected


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory) -> Path:
    """A complete table of a configuration no CLI build has (the synthetic one)."""
    return write_synthetic(tmp_path_factory.mktemp("cli") / "synth.zarr")


# -- item 9 -----------------------------------------------------------------------------------
def test_resume_and_force_together_are_refused(tmp_path):
    _one_line_error(["build", "S1002", "UIC60", *QUICK, "--out", str(tmp_path / "t.zarr"),
                     "--resume", "--force"], "--resume and --force contradict")
    _no_debris(tmp_path, set())


def test_resume_of_a_complete_table_of_another_configuration_is_refused(synthetic):
    before = fmt.read_root_attrs(synthetic)
    line = _one_line_error(["build", "S1002", "UIC60", *QUICK, "--out", str(synthetic),
                            "--resume"], "another configuration", "--force")
    assert "nothing to resume" not in line and "wheel" in line  # names what differs
    assert fmt.read_root_attrs(synthetic) == before  # kept, untouched


def test_resume_of_an_incomplete_table_of_another_configuration_is_refused(tmp_path):
    from tablegen.table.writer import TableWriter

    out = tmp_path / "t.zarr"
    TableWriter.create(out, attrs={"wheel": "S1002", "rail": "UIC60"}).close()
    _one_line_error(["build", "S1002", "UIC60", *QUICK, "--out", str(out), "--resume"],
                    "incomplete table of another configuration")


# -- item 8: outputs that cannot be written, refused before the work --------------------------
def test_resume_into_a_folder_that_is_not_a_table_is_refused_before_building(tmp_path):
    folder = tmp_path / "results"
    folder.mkdir()
    (folder / "notes.txt").write_text("mine")
    _one_line_error(["build", "S1002", "UIC60", *QUICK, "--out", str(folder), "--resume"],
                    "not a zarr v3 group", "--resume finishes only one")
    _no_debris(tmp_path, {"results"})
    _no_debris(folder, {"notes.txt"})


@pytest.mark.parametrize("case", ["under a file", "name too long", "a device"])
def test_an_output_that_cannot_be_written_is_refused_before_building(tmp_path, case):
    (tmp_path / "file.txt").write_text("x")
    out, wanted = {
        "under a file": (tmp_path / "file.txt" / "t.zarr", "is not a folder"),
        "name too long": (tmp_path / ("t" * 300 + ".zarr"), "longer than"),
        "a device": (Path("/dev/null"), "not a regular file or directory"),
    }[case]
    _one_line_error(["build", "S1002", "UIC60", *QUICK, "--out", str(out)], wanted)
    _no_debris(tmp_path, {"file.txt"})


def test_a_nul_in_a_path_is_a_usage_error_not_a_traceback(tmp_path, synthetic):
    from tablegen.table.output import BuildError, check_output

    for args in (["build", "S1002", "UIC60", "--out", f"{tmp_path}/t\0.zarr"],
                 ["check", f"{synthetic}\0"], ["check", str(synthetic), "--json", "r\0.json"]):
        res = CliRunner().invoke(main, args)
        assert res.exit_code == 2 and "NUL character" in res.output, res.output  # click usage
        assert isinstance(res.exception, SystemExit)
    with pytest.raises(BuildError, match="NUL"):
        check_output(Path(f"{tmp_path}/t\0.zarr"), resume=False, force=False)


@pytest.mark.parametrize("args,wanted", [
    (["check", "{table}", "--json", "{tmp}/file.txt/r.json"], "--json"),
    (["check", "{table}", "--json", "{tmp}"], "it is a folder"),
    (["check", "{table}", "--plot", "{tmp}/file.txt"], "it is a file"),
    (["check", "{table}", "--plot", "{tmp}/file.txt/figs"], "--plot"),
    (["plot", "{table}", "--out", "{tmp}/file.txt"], "it is a file"),
    (["bench", "{table}", "--json", "{tmp}/file.txt/b.json"], "--json"),
    (["geometry", "S1002", "UIC60", "--csv", "{tmp}/file.txt/g.csv"], "--csv"),
    (["geometry", "S1002", "UIC60", "--plot", "{tmp}/file.txt/g.png"], "--plot"),
])
def test_report_outputs_that_cannot_be_written_are_refused_before_the_work(
        synthetic, tmp_path, args, wanted):
    """`check` runs minutes of work before writing its report: a --json or --plot path that
    cannot be written is refused first (here the synthetic table, whose profiles are not in
    the library, would fail later: the refusal must be about the output)."""
    (tmp_path / "file.txt").write_text("x")
    argv = [a.format(table=synthetic, tmp=tmp_path) for a in args]
    _one_line_error(argv, wanted, "cannot write")
    assert (tmp_path / "file.txt").read_text() == "x"


def test_a_read_only_folder_is_refused_even_when_run_as_root(tmp_path, monkeypatch):
    """As root the chmod test above cannot run; what it checks is `os.access` of the folder
    (false on a read-only mount for root too): simulated here."""
    import tablegen.table.output as output

    monkeypatch.setattr(output.os, "access", lambda path, mode: False)
    _one_line_error(["build", "S1002", "UIC60", *QUICK, "--out", str(tmp_path / "t.zarr")],
                    "not a writable folder")
    _no_debris(tmp_path, set())


def test_a_name_leaving_no_room_for_its_work_folder_is_refused(tmp_path):
    """A 252-byte table name is valid, its `.work` folder and `.lock` file (257 bytes) are
    not: refused before the work, not when the work folder is created."""
    _one_line_error(["build", "S1002", "UIC60", *QUICK, "--out", str(tmp_path / ("t" * 252))],
                    "longer than", ".work")
    _no_debris(tmp_path, set())


def test_a_symbolic_link_loop_on_the_way_is_refused(tmp_path):
    (tmp_path / "a").symlink_to(tmp_path / "b")
    (tmp_path / "b").symlink_to(tmp_path / "a")
    _one_line_error(["build", "S1002", "UIC60", *QUICK, "--out", str(tmp_path / "a" / "t.zarr")],
                    "cannot write")
