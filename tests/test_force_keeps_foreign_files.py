"""`--force` replaces a table, never anything else: a user's folder or file survives it, and
the refused build leaves no work folder behind."""

from click.testing import CliRunner

from tablegen.cli import main


def test_force_refuses_a_folder_or_file_that_is_not_a_table_and_deletes_nothing(tmp_path):
    folder = tmp_path / "d"
    folder.mkdir()
    (folder / "thesis.tex").write_text("x")
    plain = tmp_path / "plain.txt"
    plain.write_text("y")
    runner = CliRunner()
    for out, kind in ((folder, "not a zarr v3 group"), (plain, "neither a zarr v3 directory")):
        res = runner.invoke(main, ["build", "S1002", "UIC60", "--quick", "--workers", "1",
                                   "--no-progress", "--force", "--out", str(out)])
        assert res.exit_code == 1 and kind in res.output, res.output
        assert "Traceback" not in res.output
    assert (folder / "thesis.tex").read_text() == "x" and sorted(folder.iterdir()) == [
        folder / "thesis.tex"]
    assert plain.read_text() == "y"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d", "plain.txt"]  # no work debris
