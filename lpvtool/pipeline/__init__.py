"""One path per job: prepare a spec, then check, design, simulate or cover it.

- :mod:`~lpvtool.pipeline.run` — :func:`~lpvtool.pipeline.run.prepare` and the jobs;
- :mod:`~lpvtool.pipeline.budget` — the work estimate and its limits, before any work.
"""
