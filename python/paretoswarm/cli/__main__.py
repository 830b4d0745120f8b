"""``python -m paretoswarm.cli``: the command line."""

from . import main

main()
