"""From LMIs to a conic problem and back: scaling, assembly, Clarabel, solve and settle.

- :mod:`~lpvtool.lmi.conic.scaling` — one state similarity and time scale for all data;
- :mod:`~lpvtool.lmi.conic.assemble` — Clarabel's conic data, assembled with numpy;
- :mod:`~lpvtool.lmi.conic.clarabel` — the PICOS interface to Clarabel;
- :mod:`~lpvtool.lmi.conic.direct` — the default path, straight to Clarabel;
- :mod:`~lpvtool.lmi.conic.solve` — one LMI test, solved and verified;
- :mod:`~lpvtool.lmi.conic.settle` — a test settled through the Lyapunov test it contains.
"""
