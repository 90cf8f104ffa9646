"""Where a build writes: its output table and work folder, and the rule for an existing table.

`check_output` is the one rule: the builder, the command line and `TableWriter.create` all go
through it. Imports nothing heavy (lookup.format is numpy only), so the command line can refuse
a bad output path in well under a second, before the builder and numba are loaded.
"""

from __future__ import annotations

import errno
import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from lookup.format import (
    FORMAT_VERSION,
    TableError,
    is_complete,
    read_root_attrs,
    storage_format,
)
from tablegen.errors import TablegenError

__all__ = ["BuildError", "BuildLockedError", "NotATableError", "NothingToResume",
           "OutputLock", "TableExistsError", "check_output", "lock_path", "output_format",
           "work_dir"]


class BuildError(TablegenError, RuntimeError):
    """A build that cannot start or continue (existing table, changed configuration, resources)."""


class TableExistsError(BuildError, TableError):
    """The output already holds a table (complete: use force; incomplete: force or resume)."""


class NotATableError(BuildError, TableError):
    """The output path exists but is not a table (a user's folder or file): never touched."""


class NothingToResume(BuildError):
    """A resume of a complete table that has no work folder left: there is nothing to do."""


class BuildLockedError(BuildError):
    """Another build holds the output's lock (`OutputLock`): it is writing the same table."""


#: Output suffixes and the container each names (`output_format`).
SUFFIX_FORMATS = {".zarr": "zarr", ".h5": "hdf5", ".hdf5": "hdf5"}


def output_format(out: Path, fmt_name: str | None) -> str:
    """The container of a build's output: ``fmt_name`` ("zarr" or "hdf5") or, if None, the one
    its suffix names (`SUFFIX_FORMATS`; another suffix: zarr). A suffix that names the other
    container than ``fmt_name`` is refused (`BuildError`): ``--out x.h5 --format zarr`` would
    write a zarr directory named x.h5."""
    by_suffix = SUFFIX_FORMATS.get(Path(out).suffix.lower())
    if fmt_name is None:
        return by_suffix or "zarr"
    if by_suffix not in (None, fmt_name):
        raise BuildError(f"{out}: the suffix {Path(out).suffix!r} names a {by_suffix} table, "
                         f"--format says {fmt_name}: give --out a matching suffix (.zarr for "
                         "zarr, .h5 or .hdf5 for hdf5) or leave --format out")
    return fmt_name


def work_dir(out: Path) -> Path:
    """The build's work folder beside its table: ``<table>.work/`` (finished tasks, identity)."""
    return out.parent / (out.name + ".work")


def check_output(out: Path, resume: bool, force: bool,
                 description: Mapping[str, Any] | None = None) -> None:
    """Refuse an output a build may not write, with the option that would help.

    An existing table is replaced only with ``force`` and finished only with ``resume``
    (`TableExistsError`); ``resume`` and ``force`` together contradict each other
    (`BuildError`); a complete table with no work folder has nothing to resume
    (`NothingToResume`), and one of another format version must be rebuilt (`BuildError`);
    with ``description`` (`BuildConfig.describe`), ``resume`` of a table
    of another configuration is refused, naming what differs (`BuildError`); an existing path
    that is not a table (a user's folder or file) is never touched, whatever the options
    (`NotATableError`, before anything is written); the nearest existing folder on the way to
    ``out`` must be a writable folder (`BuildError`).
    """
    out = Path(out)
    check_writable(out, room=len(".work"))  # first: a name too long or with a NUL cannot even
    # be looked at (room: the work folder's and lock file's names are 5 bytes longer)
    if resume and force:
        raise BuildError("--resume and --force contradict each other: --resume finishes an "
                         "interrupted build of the same configuration, --force starts over; "
                         "give one of them")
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
    if resume and out.exists() and is_complete(out):
        try:
            version = read_root_attrs(out).get("format_version")
        except TableError:  # an old HDF5 table's attributes may not read: it is not ours
            version = None
        if version != FORMAT_VERSION:
            raise BuildError(f"{out} is a complete table of format_version {version!r}; this "
                             f"tablegen writes format_version {FORMAT_VERSION} (the lookup "
                             "reads no other): rebuild it with --force")
    if resume and out.exists() and description is not None:
        _check_same_configuration(out, description)
    if resume and out.exists() and is_complete(out) and not work_dir(out).exists():
        raise NothingToResume(f"{out} is already complete: nothing to resume (use --force to "
                              "rebuild)")


def check_writable(out: Path, what: str = "", room: int = 0) -> None:
    """Refuse an output path that cannot be written, before any work: the nearest existing
    folder on the way to it must be a writable folder (not a file, not read-only), and the
    name itself must be usable (no NUL; ``room`` bytes shorter than the file system allows, for
    names derived from it). ``what`` names the option in the message (e.g. "--json")."""
    out = Path(out)
    label = f"{what} {out}" if what else str(out)
    if "\0" in os.fspath(out):
        raise BuildError(f"cannot write {label}: the path contains a NUL character")
    try:
        folder = out.parent.resolve()
        while not folder.exists():
            folder = folder.parent
    except (OSError, ValueError, RuntimeError) as exc:  # RuntimeError: a symbolic-link loop
        raise BuildError(f"cannot write {label}: {exc}") from None
    try:
        max_name = os.pathconf(folder, "PC_NAME_MAX") if folder.is_dir() else 255
    except (OSError, ValueError):  # a file system that does not say: the common limit
        max_name = 255
    if not folder.is_dir():
        raise BuildError(f"cannot write {label}: {folder} is not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise BuildError(f"cannot write {label}: {folder} is not a writable folder")
    names = [*out.parts[:-1], out.name + "x" * room] if out.name else list(out.parts)
    too_long = [part for part in names if len(os.fsencode(part)) > max_name]
    if too_long:
        raise BuildError(f"cannot write {label}: the name {too_long[0][:40]!r}... is longer than "
                         f"the file system's {max_name - room if room else max_name} bytes"
                         + (f" ({room} bytes left for '<name>.work')" if room else ""))
    if len(os.fsencode(os.path.abspath(out))) > 4000:
        raise BuildError(f"cannot write {label}: the path is too long")


def _check_same_configuration(out: Path, description: Mapping[str, Any]) -> None:
    """Refuse to resume ``out`` if its table was started by a build of another configuration
    (its ``build_identity`` attribute differs from the identity of ``description``)."""
    from lookup.format import config_identity

    try:
        attrs = read_root_attrs(out)
    except TableError:
        return  # an unreadable table: check_output's other rules and the build decide
    if attrs.get("build_identity") == config_identity(description):
        return
    plain = json.loads(json.dumps(dict(description)))
    stored = {**attrs, "grids": {k: v for k, v in dict(attrs.get("grids") or {}).items()
                                 if k != "nslots"}}
    differ = [k for k in plain if stored.get(k) != plain[k]] or ["build_identity"]
    state = "complete" if attrs.get("complete") is True else "incomplete"
    raise BuildError(f"{out} is a{'n' if state[0] == 'i' else ''} {state} table of another "
                     f"configuration (differs in: {', '.join(differ)}): --resume finishes only "
                     "a build of the same configuration; use --force to replace it, or "
                     "another --out")


def lock_path(out: Path) -> Path:
    """The lock file of a build of ``out``: ``<table>.lock`` beside the table (its real path:
    two spellings of one output, through a symbolic link or ``./``, share one lock)."""
    out = Path(os.path.realpath(out))
    return out.parent / (out.name + ".lock")


_LOCK_TAG = "tablegen build lock"


class OutputLock:
    """An exclusive lock on a build's output for the build's whole life (``fcntl.flock`` on
    `lock_path`, non-blocking): a second build of the same output is refused at once
    (`BuildLockedError`, naming the other build's pid) instead of mixing its results into the
    first one's. The lock file holds the owner's pid and is removed on release; the kernel
    releases the lock of a killed build by itself (a stale file is simply locked again).

        with OutputLock(out):
            ...   # check the output, write the work folder and the table, rename, clean up
    """

    def __init__(self, out: Path):
        self.out = Path(out)
        self.path = lock_path(self.out)
        self._fd: int | None = None

    def acquire(self) -> None:
        import fcntl

        while True:
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as exc:
                raise BuildError(f"cannot create the lock file {self.path}: {exc.strerror}"
                                 ) from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                owner = _read_lock(fd)
                if exc.errno in (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS):
                    import warnings  # a file system without flock (some network mounts)

                    warnings.warn(f"{self.path}: this file system cannot lock files "
                                  f"({exc.strerror}): a concurrent build of {self.out} would "
                                  "not be detected", RuntimeWarning, stacklevel=3)
                    self._fd = fd
                    return
                os.close(fd)
                if exc.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                    raise BuildError(f"cannot lock {self.path}: {exc.strerror}") from None
                raise BuildLockedError(
                    f"{self.out} is being written by another build ({owner or 'pid unknown'}, "
                    f"lock {self.path}): wait for it to finish, or choose another --out"
                ) from None
            try:  # the file we locked must still be the one at the path (not unlinked by a
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino  # releasing owner)
            except FileNotFoundError:
                same = False
            if not same:
                os.close(fd)
                continue
            content = _read_lock(fd, raw=True)
            if content and not content.startswith(_LOCK_TAG):
                os.close(fd)
                raise BuildError(f"{self.path} exists and is not a tablegen lock file: "
                                 "choose another --out")
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{_LOCK_TAG}: pid {os.getpid()}\n".encode(), 0)
            self._fd = fd
            return

    def release(self) -> None:
        if self._fd is None:
            return
        try:
            os.unlink(self.path)  # while still locked: a waiting opener sees another inode
        except FileNotFoundError:
            pass
        os.close(self._fd)  # releases the flock
        self._fd = None

    def __enter__(self) -> OutputLock:
        self.acquire()
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def _read_lock(fd: int, raw: bool = False) -> str:
    """The lock file's text (``raw``) or its owner ("pid N")."""
    try:
        text = os.pread(fd, 200, 0).decode("utf-8", "replace").strip()
    except OSError:
        return ""
    if raw:
        return text
    return text.split(": ", 1)[1] if text.startswith(_LOCK_TAG + ": ") else text


def read_creep_cache(cache: Path, key: str, shape: tuple[int, ...]):
    """The creep table stored in ``cache`` if it is a valid entry of ``key`` whose shape
    begins with ``shape``,
    else None: an entry that is unreadable (truncated, bit-flipped: not a zip), lacks its key
    or checksum (a foreign or older file), holds another key or shape, or fails its checksum
    (altered values) is reported with a warning, removed, and the creep table is recomputed;
    it is never reused silently."""
    import warnings
    import zipfile

    import numpy as np

    from lookup.format import array_sha256

    if not cache.exists():
        return None
    why = None
    try:
        with np.load(cache, allow_pickle=False) as z:
            names = set(z.files)
            if not {"F", "key", "sha256"} <= names:
                why = "it lacks its key or checksum"
            else:
                F, stored_key, digest = z["F"], str(z["key"]), str(z["sha256"])
                if stored_key != key:
                    why = "it holds another creep table (key)"
                elif F.shape[:len(shape)] != tuple(shape) or F.dtype != np.float64:
                    why = f"its shape {F.shape} {F.dtype} is not {tuple(shape)}... float64"
                elif array_sha256(F) != digest:
                    why = "its values do not match their checksum"
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as exc:
        why = f"it cannot be read ({type(exc).__name__}: {exc})"
    if why is None:
        return F
    warnings.warn(f"creep cache {cache} ignored and recomputed: {why}", RuntimeWarning,
                  stacklevel=3)
    try:
        cache.unlink()
    except OSError:
        pass
    return None


def creep_cache_entry(F, key: str) -> dict:
    """The arrays of a creep-cache entry of ``key``: F, its key and its checksum."""
    import numpy as np

    from lookup.format import array_sha256

    F = np.ascontiguousarray(F, dtype=np.float64)
    return {"F": F, "key": np.array(key), "sha256": np.array(array_sha256(F))}
