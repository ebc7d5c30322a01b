"""The LPV plant: the model, its parameter box, and the covering by fictitious parameters.

- :mod:`~lpvtool.plant.polytope` — the parameter box, its 2^q vertices and α (eqs. 7–8);
- :mod:`~lpvtool.plant.model` — the LPV model A(θ), B(θ), C(θ), D(θ) built from a spec;
- :mod:`~lpvtool.plant.cover` — fictitious parameters for non-multi-affine terms
  (Remark 2.1.1).
"""
