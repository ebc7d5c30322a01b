"""``python -m lpvtool``: the same command line as ``lpvtool``."""

from lpvtool.cli import main

if __name__ == "__main__":
    main()
