"""Contact mechanics of one contact: Hertz (normal), Kalker (linear creep coefficients),
FASTSIM (tangential forces), Kalker's exact steady-rolling theory (tangential forces, the
reference FASTSIM approximates), and the direct model that chains them after the contact
search.

``hertz``, ``kalker``, ``fastsim``, ``exact``, ``direct``. SI units; signs in
docs/CONVENTIONS.md.
"""
