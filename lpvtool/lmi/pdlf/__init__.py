"""Parameter-dependent Lyapunov functions P(θ) under rate bounds on θ(t).

- :mod:`~lpvtool.lmi.pdlf.types` — rate boxes, the form of P(θ), the result;
- :mod:`~lpvtool.lmi.pdlf.rate_map` — rate bounds of scheduling coordinates;
- :mod:`~lpvtool.lmi.pdlf.coefficients` — the Bernstein coefficients of the conditions;
- :mod:`~lpvtool.lmi.pdlf.solve` — the conditions, solved, verified and refined;
- :mod:`~lpvtool.lmi.pdlf.grid` — the certificate held against the true closed loop.
"""
