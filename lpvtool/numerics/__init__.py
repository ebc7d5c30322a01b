"""Numerics under everything: intervals, float evaluation, the H∞ norm, rounding, arrays.

- :mod:`~lpvtool.numerics.intervals` — interval enclosures of the spec's expressions
  (python-flint arb balls, outward rounded);
- :mod:`~lpvtool.numerics.boxes` — inf-sup bounds of sympy expressions over a whole box
  (mpmath, imported on first use; cover and PDLF rates);
- :mod:`~lpvtool.numerics.interval64` — batched float64 intervals and the rigorous
  Cholesky test;
- :mod:`~lpvtool.numerics.evaluate` — float evaluation of the model's entries;
- :mod:`~lpvtool.numerics.hinf` — the H∞ norm of an LTI system;
- :mod:`~lpvtool.numerics.rounding` — printed bounds rounded to their safe side;
- :mod:`~lpvtool.numerics.arrays` — small array helpers.
"""
