"""Every result as a JSON-ready dict, and the atomic writes of report files.

- :mod:`~lpvtool.report.build` — check, design, cover, augmented and simulation reports;
- :mod:`~lpvtool.report.files` — a file written whole or not at all.
"""
