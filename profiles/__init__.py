"""The named profile library, shipped as package data: installed as ``tablegen.library``.

Holds no code. ``tablegen.profiles.LIBRARY_DIR`` is this folder, in a source checkout (the
editable install maps ``tablegen.library`` here) and in an installed wheel alike; see README.md.
"""
