"""``python -m etkb``: the same command line as ``etkb``."""

from .cli import main

main()
