"""``python -m lpvtool.cli``: the same as the ``lpvtool`` script."""

from lpvtool.cli.main import main

main()
