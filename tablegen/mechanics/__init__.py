"""Contact mechanics of one contact: Hertz (normal), Kalker (linear creep coefficients),
FASTSIM (tangential forces), and the direct model that chains them after the contact search.

``hertz``, ``kalker``, ``fastsim``, ``direct``. SI units; signs in docs/CONVENTIONS.md.
"""
