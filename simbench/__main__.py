"""``python -m simbench``: the same command line as ``simbench``."""

from simbench.cli import main

main()
