"""``python -m shaftpad.cli ARGS``: the same as the ``shaftpad`` command."""

import sys

from shaftpad.cli import main

sys.exit(main())
