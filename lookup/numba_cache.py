"""The one keying of numba's on-disk cache: a folder per state of the sources.

numba's cache notices a change of the file that defines a cached function, not of the modules
it calls (an inlined lookup kernel inside examples/, a kernel a `lookup.cabi` cfunc inlines),
nor of the pinned package versions. `source_key` hashes all of them; `use_keyed_cache` points
``NUMBA_CACHE_DIR`` at ``.numba_cache/<key>`` of the source checkout, unless it is set already
(tests/conftest.py and the ``tablegen`` CLI call it; `lookup.cabi` makes the key a constant of
its cfuncs). It must run before numba is imported, so this module imports nothing but the
standard library. ``python -m lookup.numba_cache`` prints the folder.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

__all__ = ["KEYED_SOURCES", "ROOT", "cache_dir", "source_key", "use_keyed_cache"]

#: The source checkout (the folder holding lookup/ and, in a checkout, pyproject.toml).
ROOT = Path(__file__).resolve().parents[1]
#: What the key covers (glob patterns under ROOT; ``**`` recursive).
KEYED_SOURCES = ("constraints.txt", "lookup/*.py", "tablegen/**/*.py", "examples/*.py")


def source_key(root: Path = ROOT) -> str:
    """SHA-1 (12 hex digits) of the `KEYED_SOURCES` under ``root``: their paths and bytes."""
    h = hashlib.sha1()
    for pattern in KEYED_SOURCES:
        for path in sorted(root.glob(pattern)):
            h.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes())
    return h.hexdigest()[:12]


def cache_dir(root: Path = ROOT) -> Path:
    """The keyed cache folder, ``root/.numba_cache/<source_key>``."""
    return root / ".numba_cache" / source_key(root)


def use_keyed_cache(root: Path = ROOT) -> str | None:
    """Set ``NUMBA_CACHE_DIR`` to `cache_dir` if it is unset and ``root`` is a source checkout
    (holds pyproject.toml; an installed package keeps numba's default). Call before numba is
    imported. Returns the folder in use (None: numba's default)."""
    if "NUMBA_CACHE_DIR" not in os.environ and (root / "pyproject.toml").is_file():
        os.environ["NUMBA_CACHE_DIR"] = str(cache_dir(root))
    return os.environ.get("NUMBA_CACHE_DIR")


if __name__ == "__main__":
    print(cache_dir())
