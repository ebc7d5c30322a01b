"""The command line, lpvtool's only I/O edge: typer, exit codes, stdout/stderr, files.

- :mod:`.base`: consoles, exit codes, the error-to-exit-code mapping, output;
- :mod:`.options`: the options several commands share, declared once;
- :mod:`.check`: ``vertices``, ``design``, ``check``, ``cover``, ``schema``;
- :mod:`.simulate`: ``simulate``;
- :mod:`.batch`: ``batch``;
- :mod:`.main`: the typer :data:`app` and the console-script entry point :func:`main`.
"""

from __future__ import annotations

from lpvtool.cli.main import app, main

__all__ = ["app", "main"]
