"""Where a build writes: its output table and work folder, and the rule for an existing table.

Imports nothing heavy (lookup.format is numpy only), so the command line can refuse a bad
output path in well under a second, before the builder and numba are loaded.
"""

from __future__ import annotations

import os
from pathlib import Path

from lookup.format import is_complete

__all__ = ["BuildError", "check_output", "work_dir"]


class BuildError(RuntimeError):
    """A build that cannot start or continue (existing table, changed configuration, resources)."""


def work_dir(out: Path) -> Path:
    """The build's work folder beside its table: ``<table>.work/`` (finished tasks, identity)."""
    return out.parent / (out.name + ".work")


def check_output(out: Path, resume: bool, force: bool) -> None:
    """Refuse an output a build may not write (`BuildError`, with the option that would help).

    An existing table is replaced only with ``force`` and finished only with ``resume``; a
    complete table with no work folder has nothing to resume; the nearest existing folder on
    the way to ``out`` must be writable.
    """
    if out.exists() and not resume and not force:
        state = "complete" if is_complete(out) else "incomplete (an interrupted build)"
        hint = "--force to replace it" + ("" if state == "complete" else ", --resume to finish it")
        raise BuildError(f"{out} exists and is {state}: use {hint}")
    if resume and out.exists() and is_complete(out) and not work_dir(out).exists():
        raise BuildError(f"{out} is already complete: nothing to resume (use --force to rebuild)")
    folder = out.parent.resolve()
    while not folder.exists():
        folder = folder.parent
    if not folder.is_dir() or not os.access(folder, os.W_OK | os.X_OK):
        raise BuildError(f"cannot write {out}: {folder} is not a writable folder")
