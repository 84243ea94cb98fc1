"""``python -m abocd``: the same command line as ``abocd``."""

import sys

from abocd.cli import main

if __name__ == "__main__":
    sys.exit(main())
