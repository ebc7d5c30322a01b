"""Finite LMI conditions that prove a closed-loop inequality for every θ of the box.

- :mod:`~lpvtool.lmi.relaxations.conditions` — vertex, pairwise (Tanaka, Ikeda and
  Wang) or all pairs, and which one a plant needs;
- :mod:`~lpvtool.lmi.relaxations.bernstein` — the Bernstein relaxation, degree
  elevation and subdivision.
"""
