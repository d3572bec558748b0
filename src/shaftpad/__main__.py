"""``python -m shaftpad ARGS``: the same as the ``shaftpad`` command."""

import sys

from shaftpad.cli import main

if __name__ == "__main__":
    sys.exit(main())
