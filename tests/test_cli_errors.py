"""One error root (tablegen.errors.TablegenError): the command line prints a one-line message
and exits 1 for every error tablegen raises on purpose (and for the runtime's TableError)."""

from __future__ import annotations

import pytest
from click.testing import CliRunner

from lookup.format import TableError
from tablegen.check import CheckError
from tablegen.cli import main
from tablegen.contact.conicity import ConicityError
from tablegen.contact.placement import PlacementError
from tablegen.contact.search import ContactSearchError
from tablegen.contact.wheelset import WheelsetError
from tablegen.errors import TablegenError
from tablegen.extras import MissingExtraError
from tablegen.mechanics.fastsim import FastsimInputError
from tablegen.mechanics.hertz import HertzInputError
from tablegen.mechanics.kalker import KalkerRangeError
from tablegen.profiles import (
    ProfileError,
    ProfileFileError,
    ProfileRangeError,
    UnknownProfileError,
)
from tablegen.table.grid import GridError
from tablegen.table.output import BuildError, NotATableError, NothingToResume, TableExistsError

ERRORS = {  # class -> the built-in bases callers may catch it by
    CheckError: (ValueError,),
    ConicityError: (ValueError,),
    ContactSearchError: (ValueError,),
    PlacementError: (ValueError,),
    WheelsetError: (ValueError,),
    FastsimInputError: (ValueError,),
    HertzInputError: (ValueError,),
    KalkerRangeError: (ValueError,),
    GridError: (ValueError,),
    ProfileError: (ValueError,),
    ProfileFileError: (ValueError,),
    ProfileRangeError: (ValueError,),
    UnknownProfileError: (ValueError, LookupError),
    MissingExtraError: (ModuleNotFoundError, ImportError),
    BuildError: (RuntimeError,),
    NothingToResume: (RuntimeError,),
    NotATableError: (RuntimeError, TableError, ValueError),
    TableExistsError: (RuntimeError, TableError, ValueError),
}


@pytest.mark.parametrize("cls", list(ERRORS), ids=lambda c: c.__name__)
def test_every_error_has_the_root_and_keeps_its_bases(cls):
    assert issubclass(cls, TablegenError)
    for base in ERRORS[cls]:
        assert issubclass(cls, base)


def _fails_with_a_message(args: list[str], *wanted: str) -> str:
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 1, res.output
    assert isinstance(res.exception, SystemExit), res.exception  # click's exit, no traceback
    assert "Traceback" not in res.output
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("Error: "), res.output
    for w in wanted:
        assert w in lines[0], res.output
    return lines[0]


def test_placement_error_is_a_message_not_a_traceback():
    """Both values inside their option ranges, but the flange backs would lie outside the gauge:
    the placement refuses it (PlacementError), before any profile search or numba."""
    _fails_with_a_message(["build", "S1002", "UIC60", "--flange-back", "1500", "--gauge", "1435"],
                          "flange_back = 1.5", "smaller than the gauge")
    _fails_with_a_message(["geometry", "S1002", "UIC60", "--flange-back", "1500", "--gauge",
                           "1435"], "flange_back = 1.5")


def test_other_error_paths_are_messages(tmp_path):
    _fails_with_a_message(["build", "NO_SUCH_WHEEL", "UIC60"], "NO_SUCH_WHEEL")  # profile
    _fails_with_a_message(["build", "S1002", "UIC60", "--ty", "5:1:0.5"], "ty")  # grid
    _fails_with_a_message(["geometry", "UIC60", "UIC60"], "UIC60")  # a rail as the wheel
    not_a_table = tmp_path / "x.zarr"
    not_a_table.mkdir()
    _fails_with_a_message(["info", str(not_a_table)], "cannot open table")  # lookup TableError
    out = tmp_path / "sub" / "t.zarr"
    from tablegen.table.writer import TableWriter

    TableWriter.create(out, attrs={}).close()  # an interrupted build's incomplete table
    _fails_with_a_message(["build", "S1002", "UIC60", "--out", str(out)],
                          "an incomplete table exists", "--resume")
