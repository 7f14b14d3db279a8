"""``python -m quadsitl.cli``: the ``quadsitl`` command."""

import sys

from quadsitl.cli import main

sys.exit(main())
