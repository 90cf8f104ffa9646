"""The command line's path type: click.Path that refuses a NUL character with a message
(click's own stat of such a path raises a ValueError traceback)."""

from __future__ import annotations

import os

import click


class SafePath(click.Path):
    """``click.Path`` (same arguments) that refuses a path containing a NUL character."""

    def convert(self, value, param, ctx):
        if "\0" in os.fspath(value):
            self.fail(f"{os.fspath(value)!r} contains a NUL character", param, ctx)
        return super().convert(value, param, ctx)
