"""Wheel-rail contact geometry: placement in the track, pair contact search, wheelset functions.

``placement`` (profiles in the track frame), ``locus`` and ``search`` (contact points of one
wheel on its rail), ``wheelset`` (rigid wheelset functions, contact jumps, the equivalent
conicity), ``conicity`` (EN 15302 from a Δr function). Import from the modules: this package
imports nothing, so that `tablegen.contact.placement` stays light (no numba) for the CLI.

SI units throughout; frames and signs in docs/CONVENTIONS.md.
"""
