"""The root of tablegen's errors.

Every error tablegen raises on purpose (bad input, a profile or table that cannot be used, a
build that cannot start, a missing optional dependency) derives from :class:`TablegenError`,
and keeps the built-in base it had (ValueError, LookupError, RuntimeError,
ModuleNotFoundError), so ``except ValueError`` still catches a bad grid. The command line
turns a `TablegenError` (and the runtime's own root, `lookup.format.TableError`) into a
one-line message and exit code 1; anything else is a bug and keeps its traceback.

Imports nothing, so that every module can use it.
"""

__all__ = ["TablegenError"]


class TablegenError(Exception):
    """An error of tablegen whose message says what is wrong and, where it can, what helps."""
