"""``python -m shaftpad.cli ARGS``: the same as the ``shaftpad`` command."""

import sys

from shaftpad.cli import main

if __name__ == "__main__":  # importing it (the API reference does) runs nothing
    sys.exit(main())
