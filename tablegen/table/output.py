"""Where a build writes: its output table and work folder, and the rule for an existing table.

`check_output` is the one rule: the builder, the command line and `TableWriter.create` all go
through it. Imports nothing heavy (lookup.format is numpy only), so the command line can refuse
a bad output path in well under a second, before the builder and numba are loaded.
"""

from __future__ import annotations

import os
from pathlib import Path

from lookup.format import TableError, is_complete, storage_format
from tablegen.errors import TablegenError

__all__ = ["BuildError", "NotATableError", "NothingToResume", "TableExistsError", "check_output",
           "work_dir"]


class BuildError(TablegenError, RuntimeError):
    """A build that cannot start or continue (existing table, changed configuration, resources)."""


class TableExistsError(BuildError, TableError):
    """The output already holds a table (complete: use force; incomplete: force or resume)."""


class NotATableError(BuildError, TableError):
    """The output path exists but is not a table (a user's folder or file): never touched."""


class NothingToResume(BuildError):
    """A resume of a complete table that has no work folder left: there is nothing to do."""


def work_dir(out: Path) -> Path:
    """The build's work folder beside its table: ``<table>.work/`` (finished tasks, identity)."""
    return out.parent / (out.name + ".work")


def check_output(out: Path, resume: bool, force: bool) -> None:
    """Refuse an output a build may not write, with the option that would help.

    An existing table is replaced only with ``force`` and finished only with ``resume``
    (`TableExistsError`); a complete table with no work folder has nothing to resume
    (`NothingToResume`); an existing path that is not a table (a user's folder or file) is
    never touched, whatever the options (`NotATableError`, before anything is written); the
    nearest existing folder on the way to ``out`` must be writable (`BuildError`).
    """
    out = Path(out)
    if out.exists():
        try:
            storage_format(out)
        except TableError as exc:
            raise NotATableError(f"{exc}: --force replaces only a table and --resume finishes "
                                 "only one; choose another --out") from None
    if out.exists() and not resume and not force:
        if is_complete(out):
            raise TableExistsError(f"{out}: a complete table exists; use --force to replace it")
        raise TableExistsError(f"{out}: an incomplete table exists (an interrupted build); use "
                               "--force to replace it, --resume to finish it")
    if resume and out.exists() and is_complete(out) and not work_dir(out).exists():
        raise NothingToResume(f"{out} is already complete: nothing to resume (use --force to "
                              "rebuild)")
    folder = out.parent.resolve()
    while not folder.exists():
        folder = folder.parent
    if not folder.is_dir() or not os.access(folder, os.W_OK | os.X_OK):
        raise BuildError(f"cannot write {out}: {folder} is not a writable folder")
